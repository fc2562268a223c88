"""navbench bench: Stable-Baselines3 is a dev extra, so its row is optional."""

import json
import sys

from typer.testing import CliRunner

from navbench.cli import app


def test_bench_train_without_sb3_skips_its_row_with_one_line(monkeypatch):
    monkeypatch.setitem(sys.modules, "stable_baselines3", None)  # as if not installed
    args = [
        "bench",
        "train",
        "--sizes",
        "1",
        "--steps",
        "10",
        "--repeats",
        "1",
        "--obstacles",
        "10",
    ]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    assert "SB3 row skipped: stable-baselines3 is not installed" in result.output
    assert "navbench population" in result.output
    data = json.loads(CliRunner().invoke(app, [*args, "--json"]).output)
    assert "sb3_td3" not in data and "not installed" in data["sb3_skipped"]
