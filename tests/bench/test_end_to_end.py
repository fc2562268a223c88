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


def test_repeats_turn_the_order_around_and_report_the_medians(monkeypatch):
    """Pairs run navbench, SB3 | SB3, navbench | navbench, SB3; SB3 gets the first run's
    robot-steps; the sides' seconds and the ratio are the medians of the pairs'."""
    from navbench.bench import end_to_end

    calls, ours, theirs = [], iter([10.0, 30.0, 20.0]), iter([50.0, 40.0, 90.0])

    def navbench_run(spec):
        calls.append("navbench")
        return {"seconds": next(ours), "robot_steps": 800, "episodes": 12}

    def sb3_run(spec, seed, robot_steps):
        calls.append(("sb3", robot_steps))
        return {"seconds": next(theirs), "robot_steps": robot_steps}

    monkeypatch.setattr(end_to_end, "time_navbench", navbench_run)
    monkeypatch.setattr(end_to_end, "time_sb3", sb3_run)
    said = []
    result = end_to_end.bench_end_to_end(load_spec(TD3), repeats=3, said=said.append)
    assert calls == ["navbench", ("sb3", 800), ("sb3", 800), "navbench", "navbench", ("sb3", 800)]
    assert [p["first"] for p in result["pairs"]] == ["navbench", "sb3", "navbench"]
    assert [p["speedup"] for p in result["pairs"]] == [5.0, 40.0 / 30.0, 4.5]
    assert result["navbench"]["seconds"] == 20.0 and result["sb3"]["seconds"] == 50.0
    assert result["speedup"] == 4.5  # the median ratio, not the ratio of the medians (2.5)
    assert said[:2] == ["pair 1 of 3: navbench", "pair 1 of 3: sb3"]
    assert said[2] == "pair 2 of 3: sb3"


def test_repeats_must_be_at_least_one():
    result = CliRunner().invoke(app, ["bench", "run", TD3, "--repeats", "0"])
    assert result.exit_code == 2 and "--repeats" in result.output


@pytest.mark.skipif(not sb3_installed(), reason="stable-baselines3 is a dev extra")
def test_two_real_pairs_take_the_same_robot_steps_and_the_ratio_is_their_median():
    args = ["bench", "run", TD3, "--episodes", "8", "--set", "algo.learning_starts=40"]
    result = CliRunner().invoke(app, [*args, "--repeats", "2", "--json"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    pairs = data["pairs"]
    assert [p["first"] for p in pairs] == ["navbench", "sb3"]
    assert data["sb3"]["robot_steps"] == data["navbench"]["robot_steps"]
    ratios = [p["sb3_s"] / p["navbench_s"] for p in pairs]
    assert [p["speedup"] for p in pairs] == pytest.approx(ratios)
    assert data["speedup"] == pytest.approx(sum(ratios) / 2)


@pytest.mark.skipif(not sb3_installed(), reason="stable-baselines3 is a dev extra")
def test_the_pairs_are_printed_with_who_ran_first(monkeypatch):
    from navbench.bench import end_to_end

    seconds = iter([10.0, 50.0, 40.0, 30.0])
    monkeypatch.setattr(
        end_to_end,
        "time_navbench",
        lambda spec: {"seconds": next(seconds), "robot_steps": 800, "episodes": 12},
    )
    monkeypatch.setattr(
        end_to_end,
        "time_sb3",
        lambda spec, seed, steps: {"seconds": next(seconds), "robot_steps": steps},
    )
    result = CliRunner().invoke(app, ["bench", "run", TD3, "--repeats", "2"])
    assert result.exit_code == 0, result.output
    assert "medians of 2 pairs" in result.output and "pair 2 of 2: sb3" in result.output
    out = " ".join(result.output.split())
    assert "│ 1 │ navbench │ 10.0 │ 50.0 │ 5.00x │" in out
    assert "│ 2 │ sb3 │ 30.0 │ 40.0 │ 1.33x │" in out


def test_runs_of_different_lengths_are_not_compared(monkeypatch):
    from navbench.bench import end_to_end

    steps = iter([800, 808])
    monkeypatch.setattr(
        end_to_end,
        "time_navbench",
        lambda spec: {"seconds": 1.0, "robot_steps": next(steps), "episodes": 12},
    )
    monkeypatch.setattr(
        end_to_end, "time_sb3", lambda spec, seed, n: {"seconds": 2.0, "robot_steps": n}
    )
    with pytest.raises(end_to_end.UnequalRunsError, match="took 800 and 808 robot-steps"):
        end_to_end.bench_end_to_end(load_spec(TD3), repeats=2)
    steps = iter([800, 808])
    result = CliRunner().invoke(app, ["bench", "run", TD3, "--no-sb3", "--repeats", "2"])
    assert result.exit_code == 1 and "Traceback" not in result.output
    assert "error: --repeats: navbench's runs took 800 and 808 robot-steps" in result.output
