"""Sweep pruners: Hyperband's rungs, its checks against the validations, a real sweep."""

import optuna
import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from navbench.cli import app
from navbench.spec import SpecError
from navbench.tuning.pruning import describe, hyperband_rungs, make_pruner
from navbench.tuning.sweep_file import load_sweep
from tests.tiny_specs import tiny_spec

BASE = tiny_spec(episodes=12, validate_every=3, validation_episodes=3, experiment="hyperband")
SWEEP = {
    "base": "base.yaml",
    "study": "hb",
    "n_startup_trials": 1,
    "pruner": "hyperband",
    "space": {"algo.actor_lr": {"type": "float", "low": 1e-4, "high": 1e-2, "log": True}},
}


def _files(folder, **changes):
    (folder / "base.yaml").write_text(yaml.safe_dump(BASE))
    path = folder / "sweep.yaml"
    path.write_text(yaml.safe_dump({**SWEEP, **changes}))
    return path


def test_hyperband_rungs_follow_successive_halving():
    # floor(log_3(900 / 100)) + 1 = 3 brackets; bracket b starts at 100 * 3**b
    assert hyperband_rungs(100, 900, 3) == [[100, 300, 900], [300, 900], [900]]
    assert hyperband_rungs(250, 1200, 2) == [[250, 500, 1000], [500, 1000], [1000]]


def test_rungs_default_to_the_validations_and_the_budget(tmp_path):
    sweep, _ = load_sweep(_files(tmp_path))
    assert (sweep.min_resource, sweep.max_resource) == (3, 12)
    pruner = make_pruner(sweep)
    assert isinstance(pruner, optuna.pruners.HyperbandPruner)
    assert describe(sweep) == "pruning: hyperband, eta 3, rungs (episodes) 3, 9; 9"


@pytest.mark.parametrize(
    ("changes", "needle"),
    [
        ({"min_resource": 4}, "sweep.min_resource: 4 episodes must be a multiple of"),
        ({"max_resource": 24}, "at most the trial budget (12)"),
        ({"min_resource": 12}, "must be below max_resource"),
        ({"set": {"train.validate_every": 0}}, "sweep.pruner: hyperband compares trials"),
    ],
)
def test_rungs_that_validations_cannot_judge_are_refused(tmp_path, changes, needle):
    with pytest.raises(SpecError, match="sweep") as caught:
        load_sweep(_files(tmp_path, **changes))
    assert needle in caught.value.lines[0]


def test_a_hyperband_sweep_runs_and_says_its_rungs(tmp_path):
    out = tmp_path / "runs"
    result = CliRunner().invoke(
        app, ["sweep", str(_files(tmp_path)), "--trials", "4", "--out", str(out)]
    )
    assert result.exit_code == 0, result.output
    assert "pruning: hyperband, eta 3, rungs (episodes) 3, 9; 9" in result.output
    trials = pd.read_csv(out / "sweeps" / "hb" / "trials.csv")
    assert len(trials) == 4 and set(trials["state"]) <= {"COMPLETE", "PRUNED"}
