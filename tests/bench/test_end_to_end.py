"""navbench bench run: one seed of a spec end to end, then Stable-Baselines3 on as many
robot-steps with the spec's settings."""

import json

import pytest
from typer.testing import CliRunner

from navbench.bench.end_to_end import sb3_model
from navbench.bench.sb3 import sb3_installed
from navbench.cli import app
from navbench.spec import load_spec

TD3 = "examples/paper/td3.yaml"


@pytest.mark.skipif(not sb3_installed(), reason="stable-baselines3 is a dev extra")
def test_both_sides_take_the_same_robot_steps_and_the_ratio_is_theirs(tmp_path):
    args = ["bench", "run", TD3, "--episodes", "12", "--set", "algo.learning_starts=40"]
    result = CliRunner().invoke(app, [*args, "--json"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    ours, theirs = data["navbench"], data["sb3"]
    assert data["algo"] == "td3" and data["episodes"] >= 12
    assert ours["robot_steps"] > 40 and ours["robot_steps"] % 8 == 0  # 8 robots per agent
    assert theirs["robot_steps"] == ours["robot_steps"]
    assert data["speedup"] == pytest.approx(theirs["seconds"] / ours["seconds"])
    assert data["machine"]["cpu"]["cores"] >= 1


@pytest.mark.skipif(not sb3_installed(), reason="stable-baselines3 is a dev extra")
def test_sb3_gets_the_specs_hyperparameters_and_robots():
    spec = load_spec(TD3)
    model = sb3_model(spec, seed=0)
    config = spec.algo.agent_config()
    assert model.n_envs == spec.train.robots_per_agent == 8
    assert (model.batch_size, model.gradient_steps) == (128, 2)
    assert model.learning_starts == config.learning_starts == 5000
    assert model.learning_rate == pytest.approx(3e-4)
    assert (model.policy_delay, model.target_policy_noise) == (2, 0.2)
    assert model.policy.net_arch == [128, 128]
    assert model.policy.critic.n_critics == config.n_critics == 2


def test_a_learner_sb3_does_not_have_is_refused_in_one_line():
    result = CliRunner().invoke(app, ["bench", "run", "examples/quick.yaml"])
    assert result.exit_code == 2
    assert "--sb3: SB3 runs td3, ddpg specs, not dl-ddpg; pass --no-sb3" in result.output


def test_a_baseline_spec_is_refused_in_one_line_before_anything_runs(tmp_path):
    spec = tmp_path / "oracle.yaml"
    spec.write_text("algo:\n  name: oracle\n")
    result = CliRunner().invoke(app, ["bench", "run", str(spec), "--no-sb3"])
    assert result.exit_code == 2
    assert "Traceback" not in result.output and "algo.name" in result.output
