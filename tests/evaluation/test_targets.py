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
