"""A real plugin package (examples/plugin, REDQ) installed with pip and used through the
``navbench`` command as a user would: listed, described in the schema, trained, evaluated,
reported, and its own hyperparameters validated."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from tests.tiny_specs import tiny_spec

PLUGIN = Path(__file__).resolve().parents[2] / "examples" / "plugin"
NAVBENCH = Path(sys.executable).with_name("navbench")


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """The plugin pip-installed (a wheel built from a copy of its source) into a folder of
    its own that the navbench processes below have on their path."""
    root = tmp_path_factory.mktemp("plugin")
    source = shutil.copytree(PLUGIN, root / "source", ignore=shutil.ignore_patterns("build"))
    site = root / "site"
    pip = [sys.executable, "-m", "pip", "install", "--quiet", "--disable-pip-version-check"]
    options = ["--no-deps", "--no-build-isolation", "--target", str(site)]
    subprocess.run([*pip, *options, str(source)], check=True)
    assert (site / "navbench_redq-0.1.0.dist-info" / "entry_points.txt").exists()
    paths = [str(site), *filter(None, [os.environ.get("PYTHONPATH")])]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(paths)}
    env.pop("MLFLOW_TRACKING_URI", None)
    return root, env


def _navbench(installed, *args, ok=True):
    root, env = installed
    result = subprocess.run(
        [str(NAVBENCH), *map(str, args)], cwd=root, env=env, capture_output=True, text=True
    )
    if ok:
        assert result.returncode == 0, result.stdout + result.stderr
    return result


def test_the_plugin_is_listed_with_its_own_description_and_fields(installed):
    listing = _navbench(installed, "list", "algos").stdout
    assert "redq" in listing and "REDQ (plugin): N critics" in listing
    schema = json.loads(_navbench(installed, "spec", "schema").stdout)
    (redq,) = [c for c in schema["$defs"]["AlgoSection"]["oneOf"] if c["title"] == "redq"]
    assert redq["properties"]["ensemble"]["default"] == 5
    assert {"subset", "noise_std", "actor_lr"} <= set(redq["properties"])


def test_the_plugin_trains_evaluates_and_reports(installed):
    root, _ = installed
    (root / "tiny.yaml").write_text(yaml.safe_dump(tiny_spec(8, 4, 4, "plugin")))
    train = ["train", "tiny.yaml", "--algo", "redq", "--set", "algo.ensemble=3", "--out", "runs"]
    _navbench(installed, *train, "-q")
    _navbench(installed, *train, "--noise-std", "0.05", "-q")
    for name in ("redq-train", "dl-redq-train"):
        evaluate = ["evaluate", f"latest:{name}", "--episodes", "5", "--obstacles", "0,5"]
        _navbench(installed, *evaluate, "--runs", "runs", "-q")
    _navbench(installed, "report", "--experiment", "plugin", "--runs", "runs", "--out", "report")
    text = (root / "report" / "report.md").read_text()
    assert "| redq-train |" in text and "| dl-redq-train |" in text
    assert "(redq as dl-redq)" in text
    spec = yaml.safe_load(next((root / "runs" / "mlartifacts").rglob("spec.yaml")).read_text())
    assert spec["algo"]["ensemble"] == 3
    # its runs still evaluate once the plugin is gone: policy files need no training code
    root, _ = installed
    bare = {k: v for k, v in os.environ.items() if k != "MLFLOW_TRACKING_URI"}  # no plugin
    evaluate = ["evaluate", "latest:redq-train", "--episodes", "3", "--obstacles", "0", "--runs"]
    result = subprocess.run(
        [str(NAVBENCH), *evaluate, "runs", "-q"], cwd=root, env=bare, capture_output=True, text=True
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert (
        "redq"
        not in subprocess.run(
            [str(NAVBENCH), "list", "algos"], cwd=root, env=bare, capture_output=True, text=True
        ).stdout
    )


def test_the_plugins_hyperparameters_are_validated(installed):
    root, _ = installed
    for sets, needles in [
        ("algo.ensembel=3", ["algo.ensembel", "unknown key for redq"]),
        ("algo.subset=9", ["algo.subset", "exceeds ensemble 5", "redq"]),
    ]:
        result = _navbench(
            installed, "train", "--algo", "redq", "--set", sets, "--out", "bad", ok=False
        )
        assert result.returncode == 2 and len(result.stderr.strip().splitlines()) == 1
        for needle in needles:
            assert needle in result.stderr
    assert not (root / "bad").exists()
