"""A real world plugin (examples/world-plugin) pip-installed and used through ``navbench``."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

PLUGIN = Path(__file__).resolve().parents[2] / "examples" / "world-plugin"
NAVBENCH = Path(sys.executable).with_name("navbench")


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    root = tmp_path_factory.mktemp("world")
    source = shutil.copytree(PLUGIN, root / "source", ignore=shutil.ignore_patterns("build"))
    pip = [sys.executable, "-m", "pip", "install", "--quiet", "--disable-pip-version-check"]
    options = ["--no-deps", "--no-build-isolation", "--target", str(root / "site")]
    subprocess.run([*pip, *options, str(source)], check=True)
    env = {**os.environ, "PYTHONPATH": str(root / "site")}
    env.pop("MLFLOW_TRACKING_URI", None)
    return root, env


def _navbench(installed, *args):
    root, env = installed
    result = subprocess.run(
        [str(NAVBENCH), *map(str, args)], cwd=root, env=env, capture_output=True, text=True
    )
    assert result.returncode == 0, result.stdout + result.stderr
    return result.stdout


def test_the_world_is_listed_trained_and_evaluated(installed):
    listing = _navbench(installed, "list", "envs")
    assert "corridor/Corridor-v0" in listing and "40 m x 9 m corridor" in listing
    world = ["--set", "env.name=corridor/Corridor-v0", "--set", "env.max_steps=40"]
    small = ["--set", "algo.learning_starts=50", "--set", "algo.hidden=[16,16]"]
    _navbench(installed, "train", *world, *small, "--algo", "td3", "--episodes", "4")
    output = _navbench(installed, "evaluate", "latest", "--episodes", "4", "--obstacles", "0,12")
    # SPL: navbench plans on its own static room only, so another world's is "n/a"
    assert "td3" in output and "n/a" in output
