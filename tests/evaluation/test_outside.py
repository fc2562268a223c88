"""Agents navbench did not train: a real Stable-Baselines3 TD3 trained here, and a
``module:function`` controller, evaluated on navbench's scenarios and reported beside its own."""

import os
import re
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

import navbench  # noqa: F401  (registers navbench's worlds)
from navbench.cli import app
from navbench.evaluation.outside import load_callable, looks_like_callable, sb3_algorithm
from tests.conftest import invoke_ok
from tests.tiny_specs import tiny_spec

runner = CliRunner()


@pytest.fixture(scope="module")
def sb3_model(tmp_path_factory):
    from stable_baselines3 import TD3

    env = gym.make("navbench/IndoorNav-v0", n_obstacles=10)
    model = TD3("MlpPolicy", env, learning_starts=50, policy_kwargs={"net_arch": [32, 32]})
    model.learn(total_timesteps=120)
    path = tmp_path_factory.mktemp("sb3") / "td3_nav.zip"
    model.save(path)
    return path, model


def test_an_sb3_model_and_a_callable_are_reported_beside_navbench_agents(
    tmp_path, sb3_model, monkeypatch
):
    path, model = sb3_model
    (tmp_path / "my_controllers.py").write_text(
        "import numpy as np\ndef straight(obs):\n    return np.tile([0.5, 0.0], (len(obs), 1))\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    out = tmp_path / "runs"
    common = ["--episodes", "5", "--obstacles", "0,5", "--runs", out, "--experiment", "mixed"]
    spec = tmp_path / "tiny.yaml"
    spec.write_text(yaml.safe_dump(tiny_spec(6, 3, 3, "mixed")))
    invoke_ok("train", spec, "--out", out, "-q")
    invoke_ok("evaluate", "latest", *common)
    invoke_ok("evaluate", path, *common, "--out", tmp_path / "sb3")
    invoke_ok("evaluate", "my_controllers:straight", *common)
    invoke_ok("report", "--experiment", "mixed", "--runs", out, "--out", tmp_path / "report")
    text = (tmp_path / "report" / "report.md").read_text()
    assert "| td3-train |" in text  # navbench's own agent
    assert "| sb3-td3 (td3_nav.zip) |" in text and "| my_controllers:straight |" in text
    assert text.count("not trained by navbench") == 2
    # the SB3 model acted on navbench's scenarios with its own deterministic policy
    import pandas as pd

    episodes = pd.read_csv(tmp_path / "sb3" / "episodes.csv")
    assert episodes["scenario_seed"].min() == 1_000_000_000 and len(episodes) == 10
    obs = np.random.default_rng(0).random((4, 16)).astype(np.float32)
    from navbench.evaluation.outside import load_sb3

    np.testing.assert_allclose(load_sb3(path)(obs), model.predict(obs, deterministic=True)[0])


def test_outside_agents_are_recognised_and_refused_clearly(tmp_path, sb3_model):
    path, _ = sb3_model
    assert sb3_algorithm(path) == "td3"
    assert looks_like_callable("pkg.mod:fn") and not looks_like_callable("latest:td3-train")
    with pytest.raises(ValueError, match="cannot import no_such_module"):
        load_callable("no_such_module:f")
    with pytest.raises(ValueError, match="numpy has no not_there"):
        load_callable("numpy:not_there")
    junk = tmp_path / "junk.zip"
    junk.write_bytes(b"not a zip")
    result = runner.invoke(app, ["evaluate", str(junk), "--runs", str(tmp_path / "r")])
    assert result.exit_code == 2 and "not a Stable-Baselines3 model file" in result.output
    assert len(result.output.strip().splitlines()) == 1


def test_every_agent_kind_joins_the_experiment_and_world_of_env_from(
    tmp_path, sb3_model, monkeypatch
):
    """Seen: outside agents and the oracle put in a run's room with ``--env-from`` still went
    to experiment ``navbench`` (a spec's experiment was joined, a run's or policy's not)."""
    from navbench.tracking import Tracker

    path, _ = sb3_model
    (tmp_path / "my_controllers.py").write_text(
        "import numpy as np\ndef straight(obs):\n    return np.tile([0.5, 0.0], (len(obs), 1))\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    out = tmp_path / "runs"
    spec = tmp_path / "tiny.yaml"
    spec.write_text(yaml.safe_dump(tiny_spec(6, 3, 3, "joined")))
    invoke_ok("train", spec, "--out", out, "-q")
    policy = next((out / "checkpoints").glob("*/policies/td3_seed0.pt"))
    common = ["--episodes", "2", "--obstacles", "0", "--runs", out, "-q"]
    sources = [spec, "latest", policy, "latest"]
    agents = [["--algo", "reactive"], ["--algo", "oracle"], [path], ["my_controllers:straight"]]
    for agent, source in zip(agents, sources, strict=True):
        invoke_ok("evaluate", *agent, "--env-from", source, *common)
    tracker = Tracker.connect(None, out, create=False)
    assert tracker.experiment_by_name("navbench") is None
    joined = tracker.experiment_by_name("joined").experiment_id
    own = tracker.search_runs([joined], "tags.`navbench.kind` != 'train'")
    evaluations = [r for r in own if r.data.tags.get("navbench.kind") in ("baseline", "external")]
    assert {r.data.tags["algo"] for r in evaluations} == {
        "reactive",
        "oracle",
        "sb3-td3",
        "my_controllers:straight",
    }
    room = "navbench/IndoorNav-v0 arena_size=24x24 max_steps=30 min_start_goal_distance=10"
    assert {r.data.tags["navbench.eval_env"] for r in evaluations} == {room}


def test_a_callable_in_the_current_folder_is_found_as_python_m_finds_it(tmp_path):
    # the navbench script's sys.path starts with its bin folder: the user's file was not found
    (tmp_path / "my_cwd_policy.py").write_text(
        "import numpy as np\ndef act(obs):\n    return np.tile([0.5, 0.0], (len(obs), 1))\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "MLFLOW_TRACKING_URI"}
    assert str(tmp_path) not in env.get("PYTHONPATH", "")  # only the package's own, if any
    navbench_script = Path(sys.executable).with_name("navbench")
    evaluate = ["evaluate", "my_cwd_policy:act", "--episodes", "2", "--obstacles", "0"]
    result = subprocess.run(
        [str(navbench_script), *evaluate, "--no-spl", "--runs", "runs", "-q"],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr
    assert "my_cwd_policy:act" in result.stdout and "logged to MLflow run" in result.stdout


def test_the_current_folder_is_on_the_path_for_that_import_only(tmp_path, monkeypatch):
    (tmp_path / "my_here_policy.py").write_text("def act(obs):\n    return obs[:, :2]\n")
    monkeypatch.chdir(tmp_path)
    monkeypatch.delitem(sys.modules, "my_here_policy", raising=False)
    before = list(sys.path)
    assert load_callable("my_here_policy:act").__module__ == "my_here_policy"
    assert sys.path == before


def test_render_films_an_sb3_model_and_a_callable(tmp_path, sb3_model, monkeypatch):
    import imageio.v3 as iio

    path, _ = sb3_model
    (tmp_path / "my_drivers.py").write_text(
        "import numpy as np\ndef straight(obs):\n    return np.tile([0.5, 0.0], (len(obs), 1))\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    for target, name in ((str(path), "sb3.gif"), ("my_drivers:straight", "straight.gif")):
        out = tmp_path / name
        result = runner.invoke(app, ["render", target, "--obstacles", "5", "--out", str(out)])
        assert result.exit_code == 0, result.output
        steps = int(re.search(r"after (\d+) steps", result.output)[1])
        assert len(iio.imread(out, index=None)) == 1 + steps  # the start, then each step
