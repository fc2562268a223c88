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
    paths = [str(root / "site"), *filter(None, [os.environ.get("PYTHONPATH")])]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(paths)}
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
    # the corridor declares a static map: SPL is planned on it (navbench 0.2 said "n/a")
    assert "td3" in output and "n/a" not in output and "SPL" in output


def test_a_world_that_declares_a_static_map_gets_the_oracle_and_gym_make(installed):
    """No change in evaluation or reporting: the corridor's features say what it offers."""
    root, env = installed
    corridor = ["--env-from", root / "corridor.yaml", "--episodes", "6", "--obstacles", "6"]
    (root / "corridor.yaml").write_text("env:\n  name: corridor/Corridor-v0\n")
    output = _navbench(installed, "evaluate", "--algo", "oracle", *corridor, "--runs", root / "o")
    assert "oracle" in output and "n/a" not in output
    code = (
        "import gymnasium as gym, navbench; "
        "e = gym.make('corridor/Corridor-v0'); o, _ = e.reset(seed=3); "
        "print(o.shape, e.unwrapped.config.arena_size)"
    )
    made = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert made.returncode == 0, made.stderr
    assert made.stdout.split() == ["(16,)", "(40.0,", "9.0)"]
