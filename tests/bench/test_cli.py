"""navbench bench: Stable-Baselines3 is a dev extra, so its row is optional."""

import json
import os
import sys

from typer.testing import CliRunner

from navbench.cli import app
from navbench.training.threads import MARGIN, candidate_counts, fastest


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
    assert "navbench td3" in result.output and "navbench sac" in result.output
    data = json.loads(CliRunner().invoke(app, [*args, "--json"]).output)
    assert "sb3_td3" not in data and "not installed" in data["sb3_skipped"]


def test_bench_train_profile_prints_where_a_step_goes():
    args = ["bench", "train", "--sizes", "2", "--steps", "10", "--repeats", "1"]
    args += ["--obstacles", "10", "--no-sb3", "--algos", "td3", "--json", "--profile"]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    profile = data["profile"]["td3"]["2"]
    for name in ("env", "acting", "replay insert", "sampling", "critic update", "actor update"):
        assert profile[name] > 0.0, name
    assert profile["other"] >= 0.0  # phases are exclusive: they never add up to more than a step
    assert 0.0 < data["floor"]["td3"]["2"] < float("inf")
    trial = data["thread_trial"]["td3"]["2"]  # ms per step at each count: the faster is kept
    assert set(trial) == {str(c) for c in candidate_counts()} and min(trial.values()) > 0.0
    assert data["threads"]["td3"]["2"] == fastest({int(c): t for c, t in trial.items()}, MARGIN)


def test_bench_train_refuses_a_baseline_in_one_line():
    result = CliRunner().invoke(app, ["bench", "train", "--algos", "td3,oracle", "--no-sb3"])
    assert result.exit_code != 0
    assert "--algos: 'oracle' is not a learning algorithm" in result.output


def test_bench_env_times_the_map_world_on_the_willow_office_in_the_same_run():
    args = ["bench", "env", "--sizes", "2", "--map-sizes", "3", "--repeats", "1", "--json"]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    assert set(data["vector"]) == {"2"} and set(data["map"]) == {"3"}
    assert data["map"]["3"] > 0.0
    assert data["machine"]["cpu"]["cores"] == os.cpu_count()  # what the figures ran on
    table = CliRunner().invoke(
        app, ["bench", "env", "--sizes", "2", "--map-sizes", "", "--repeats", "1"]
    )
    assert table.exit_code == 0 and "Willow" not in table.output


def test_the_long_preset_times_twenty_thousand_steps_in_one_repeat(monkeypatch):
    import navbench.bench as bench
    from navbench.cli.bench import LONG_STEPS

    asked = {}

    def timed(**kwargs):  # the run itself takes minutes: what it is asked for is the point
        asked.update(kwargs)
        return {"navbench": {"1": 1.0}, "floor": {}, "threads": {}, "sb3_skipped": "no"}

    monkeypatch.setattr(bench, "bench_train", timed)
    args = ["bench", "train", "--long", "--steps", "10", "--sizes", "1", "--no-sb3", "--json"]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    assert LONG_STEPS >= 20_000 and (asked["steps"], asked["repeats"]) == (LONG_STEPS, 1)
