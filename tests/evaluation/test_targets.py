"""What navbench evaluate evaluates, and with which defaults: a training run's eval: section."""

import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from navbench.cli import app
from tests.tiny_specs import tiny_spec

runner = CliRunner()


def test_a_runs_eval_section_sets_the_defaults_and_flags_override(tmp_path):
    spec = tiny_spec(6, 3, 3, "evaldefaults")
    spec["eval"] = {"episodes": 4, "obstacles": [0, 3], "sensor_noise": [0.0, 0.1]}
    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump(spec))
    out = tmp_path / "runs"
    assert runner.invoke(app, ["train", str(path), "--out", str(out), "-q"]).exit_code == 0

    def summary(*flags):
        folder = tmp_path / f"eval{len(flags)}"
        args = ["evaluate", "latest", "--runs", str(out), "--out", str(folder), *flags]
        result = runner.invoke(app, args)
        assert result.exit_code == 0, result.output
        return pd.read_csv(folder / "summary.csv")

    plain = summary()  # nothing given: the spec's eval: block
    assert set(plain["obstacles"]) == {0, 3} and set(plain["sensor_noise"]) == {0.0, 0.1}
    assert set(plain["episodes"]) == {4} and len(plain) == 2 * 2 * 2  # seeds x counts x noise
    flagged = summary("--episodes", "2", "--obstacles", "5")
    assert set(flagged["obstacles"]) == {5} and set(flagged["episodes"]) == {2}
    assert set(flagged["sensor_noise"]) == {0.0, 0.1}  # not given: still the spec's


@pytest.mark.parametrize(
    ("name", "episodes", "obstacles"),
    [("quick.yaml", 200, {0, 6, 12}), ("paper.yaml", 1000, {100, 150, 200})],
)
def test_the_example_specs_eval_blocks_take_effect(name, episodes, obstacles):
    from pathlib import Path

    from navbench.evaluation.targets import EvaluationTarget, evaluation_plan
    from navbench.spec import load_spec

    spec = load_spec(Path(__file__).resolve().parents[2] / "examples" / name)
    target = EvaluationTarget([], spec.env.params(), spec.env.name, None, None)
    target.eval_defaults = spec.eval
    conds, count = evaluation_plan(target)
    assert count == episodes and {c.obstacles for c in conds} == obstacles
    conds, count = evaluation_plan(target, obstacles="3", episodes=7)
    assert count == 7 and {c.obstacles for c in conds} == {3}


def test_a_policy_file_plays_its_own_room_and_a_baseline_any_room(tmp_path):
    # policy files carried no environment: a quick-room policy was scored in the 60 m arena
    from navbench.evaluation.targets import file_target
    from navbench.tracking import Tracker
    from tests.conftest import invoke_ok

    spec = tmp_path / "tiny.yaml"
    spec.write_text(yaml.safe_dump(tiny_spec(6, 3, 3, "rooms")))
    out = tmp_path / "runs"
    invoke_ok("train", spec, "--out", out, "-q")
    policy = next((out / "checkpoints").glob("*/policies/td3_seed0.pt"))
    target = file_target(policy)
    assert target.env_params["arena_size"] == (24.0, 24.0) and target.env_params["max_steps"] == 30
    common = ["--episodes", "3", "--runs", out, "-q", "--experiment", "rooms"]
    invoke_ok("evaluate", policy, "--obstacles", "0,5", *common)  # 24 m room: 5 cylinders fit
    invoke_ok("evaluate", "latest", "--obstacles", "0", *common)
    invoke_ok("evaluate", "--algo", "reactive", "--env-from", spec, "--obstacles", "0", *common)
    invoke_ok("evaluate", "--algo", "reactive", "--obstacles", "0", *common)  # the 60 m room
    tracker = Tracker.connect(None, out, create=False)
    (experiment,) = [e for e in tracker.experiments() if e.name == "rooms"]
    worlds = {
        r.data.tags.get("navbench.eval_env")
        for r in tracker.search_runs(
            [experiment.experiment_id], "tags.`navbench.kind` = 'baseline'"
        )
    }
    assert worlds == {
        "navbench/IndoorNav-v0",
        "navbench/IndoorNav-v0 arena_size=24x24 max_steps=30 min_start_goal_distance=10",
    }
    invoke_ok(
        "report", "--experiment", "rooms", "--runs", out, "--out", tmp_path / "r", "--no-figures"
    )
    text = (tmp_path / "r" / "report.md").read_text()
    assert "**Rows were evaluated in different worlds**" in text
    table2 = text.split("## Table 3")[0]
    assert table2.count("| reactive-evaluate") == 2  # one row per world, never merged


def test_the_oracle_is_not_applicable_where_obstacles_move():
    from navbench.evaluation.targets import baseline_target

    with pytest.raises(ValueError, match="not applicable to navbench/IndoorNavDynamic-v0"):
        baseline_target("oracle", "navbench/IndoorNavDynamic-v0")


def test_a_small_rooms_files_runs_and_tables_stay_in_that_room(tmp_path):
    # found by a walk through the README with examples/quick.yaml
    from tests.conftest import invoke_ok

    spec = tiny_spec(6, 3, 3, "small")
    spec["eval"] = {"episodes": 3, "obstacles": [0, 4]}
    path = tmp_path / "small.yaml"
    path.write_text(yaml.safe_dump(spec))
    out = tmp_path / "store"
    shown = invoke_ok("train", path, "--runs", out, "-q")
    assert f" --runs {out}" in shown.split("next: navbench evaluate")[1].splitlines()[0]
    policy = next((out / "checkpoints").glob("*/policies/td3_seed0.pt"))
    summary_dir = tmp_path / "policy-eval"
    invoke_ok("evaluate", policy, "--runs", out, "--out", summary_dir, "-q")  # no flags
    summary = pd.read_csv(summary_dir / "summary.csv")
    assert set(summary["obstacles"]) == {0, 4} and set(summary["episodes"]) == {3}
    # a baseline put in the spec's room lands in the spec's experiment
    invoke_ok("evaluate", "--algo", "reactive", "--env-from", path, "--runs", out, "-q")
    stress = ["--obstacles", "4", "--fault", "runaway", "--fault-probs", "0,0.3", "-q"]
    invoke_ok("evaluate", "latest", "--runs", out, *stress)
    invoke_ok(
        "report", "--experiment", "small", "--runs", out, "--out", tmp_path / "r", "--no-figures"
    )
    text = (tmp_path / "r" / "report.md").read_text()
    assert "| reactive-evaluate" in text
    assert "Table 4: success rate (%) at 4 obstacles under 'runaway' faults" in text
    # the room's own count: 150 cylinders do not fit in this 24 m room
    assert (
        "Nothing evaluated for this table yet: `navbench evaluate RUN --obstacles 4 --sensor"
        in text
    )


def test_a_world_gets_only_the_condition_keywords_it_takes():
    """A world that declares it takes no counts, faults or noise never sees those keywords (its
    factory would raise on them); asking for one is refused by its option."""
    import gymnasium as gym

    from navbench.envs import IndoorNavVectorEnv
    from navbench.envs.features import CONDITION_KEYWORDS, WorldFeatures
    from navbench.evaluation.conditions import Condition, evaluate_agents
    from navbench.evaluation.targets import baseline_target, check_conditions

    class Plain(IndoorNavVectorEnv):
        """Its own five cylinders; no conditions."""

        features = WorldFeatures(static_map=True, conditions=())

        def __init__(self, num_envs=1, **params):
            given = [key for key in CONDITION_KEYWORDS if key in params]
            if given:
                raise TypeError(f"unexpected keyword {given[0]}")
            room = {"arena_size": (24.0, 24.0), "n_obstacles": 5, "min_start_goal_distance": 10.0}
            super().__init__(num_envs=num_envs, **{**room, **params})

    gym.register(id="tests/Plain-v0", vector_entry_point=Plain)
    try:
        clean = [Condition(0, "none", 0.0, 0.0)]
        check_conditions("tests/Plain-v0", {}, clean)
        target = baseline_target("reactive", "tests/Plain-v0")
        _, summary = evaluate_agents(target.agents, clean, 4, {}, "tests/Plain-v0")
        assert summary[0]["episodes"] == 4 and summary[0]["spl"] == summary[0]["spl"]
        for cond, option in [
            (Condition(100, "none", 0.0, 0.0), "--obstacles"),
            (Condition(0, "none", 0.0, 0.1), "--sensor-noise"),
            (Condition(0, "runaway", 0.1, 0.0), "--fault"),
        ]:
            with pytest.raises(ValueError, match=f"^{option}: tests/Plain-v0 does not take"):
                check_conditions("tests/Plain-v0", {}, [cond])
    finally:
        del gym.registry["tests/Plain-v0"]
