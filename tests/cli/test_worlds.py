"""The second world through the CLI: trained, evaluated and reported, with pedestrians drawn and
SPL marked not applicable."""

import re

import pandas as pd
import yaml
from typer.testing import CliRunner

from navbench.cli import app
from tests.conftest import invoke_ok
from tests.tiny_specs import tiny_spec

runner = CliRunner()


def test_the_dynamic_world_trains_evaluates_and_reports(tmp_path):
    spec = tmp_path / "tiny.yaml"
    spec.write_text(yaml.safe_dump(tiny_spec(8, 4, 4, "worlds")))
    out = tmp_path / "runs"
    world = ["--set", "env.name=IndoorNavDynamic-v0", "--set", "env.n_pedestrians=4"]
    invoke_ok("train", spec, *world, "--algo", "sac", "--out", out, "-q")
    csvs = tmp_path / "eval"
    output = invoke_ok(
        "evaluate", "latest", "--episodes", "6", "--obstacles", "0,5", "--runs", out, "--out", csvs
    )
    assert "n/a" in output  # SPL: the oracle's static-map plan does not apply
    # which run 'latest' is (the newest of the store, whichever experiment: a walk's surprise)
    assert re.search(r"latest: run \w{32} named sac-train, experiment worlds, started ", output)
    summary = pd.read_csv(csvs / "summary.csv")
    assert not summary["spl_applicable"].any() and summary["spl"].isna().all()
    report = tmp_path / "report"
    invoke_ok("report", "--experiment", "worlds", "--out", report, "--runs", out)
    assert "| sac-train |" in (report / "report.md").read_text()
    assert (report / "trajectory_5.png").exists()


def test_unknown_world_keys_name_the_world(tmp_path):
    out = tmp_path / "runs"
    result = runner.invoke(app, ["train", "--set", "env.n_pedestrians=3", "--out", str(out)])
    assert result.exit_code == 2
    assert "env.n_pedestrians: unknown key for navbench/IndoorNav-v0" in result.output
    world = ["--set", "env.name=IndoorNavDynamic-v0", "--set", "env.n_pedestrians=-2"]
    result = runner.invoke(app, ["train", *world, "--out", str(out)])
    assert result.exit_code == 2 and "env.n_pedestrians: must be an integer" in result.output
    assert not out.exists()
