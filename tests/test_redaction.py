"""Passwords in URIs are masked wherever navbench shows or records them."""

import pytest
from typer.testing import CliRunner

from navbench.cli import app
from navbench.redaction import mask_uri
from navbench.spec import build_spec
from navbench.tracking import Tracker
from navbench.tuning.sweep import study_run
from navbench.tuning.sweep_file import SweepSpec


@pytest.mark.parametrize(
    ("uri", "shown"),
    [
        ("postgresql://alice:s3cret@db:5432/optuna", "postgresql://alice:***@db:5432/optuna"),
        ("http://bob:pw@mlflow:5000", "http://bob:***@mlflow:5000"),
        ("postgresql://db/optuna?user=a&password=x", "postgresql://db/optuna?user=a&password=***"),
        ("postgresql://alice@db/optuna", "postgresql://alice@db/optuna"),  # no password in it
        ("sqlite:///runs/mlflow.db", "sqlite:///runs/mlflow.db"),  # exactly as given
        # SQLAlchemy takes /, ? and # in a password, where urlsplit ends the host: all shown
        ("postgresql://bob:pa/ss@db:9/optuna", "postgresql://bob:***@db:9/optuna"),
        ("postgresql://bob:p?a#s@db/optuna", "postgresql://bob:***@db/optuna"),
        ("postgresql://bob:pw@db/optuna?options=a@b", "postgresql://bob:***@db/optuna?options=a@b"),
        (None, None),
    ],
)
def test_mask_uri(uri, shown):
    assert mask_uri(uri) == shown


def test_recorded_specs_and_params_hold_no_password():
    spec = build_spec({"tracking": {"tracking_uri": "http://bob:s3cret@mlflow:5000"}})
    assert spec.tracking.tracking_uri == "http://bob:s3cret@mlflow:5000"  # used as given
    assert "s3cret" not in spec.to_yaml() and "bob:***@mlflow" in spec.to_yaml()
    assert spec.flat()["tracking.tracking_uri"] == "http://bob:***@mlflow:5000"


def test_a_study_run_records_its_storage_without_the_password(tmp_path):
    tracker = Tracker.connect(None, tmp_path)
    sweep = SweepSpec.model_validate(
        {"base": None, "space": {"algo.actor_lr": {"type": "float", "low": 1e-4, "high": 1e-3}}}
    )
    run = study_run(tracker, tracker.experiment_id("s"), sweep, "postgresql://a:s3cret@db/o")
    assert tracker.get_run(run).data.params["storage"] == "postgresql://a:***@db/o"


def test_an_unreachable_server_is_named_without_the_password(tmp_path):
    out = tmp_path / "runs"
    result = CliRunner().invoke(
        app, ["train", "--tracking-uri", "http://bob:s3cret@127.0.0.1:9", "--out", str(out)]
    )
    assert result.exit_code == 2 and "cannot reach" in result.output
    assert "s3cret" not in result.output and "bob:***@127.0.0.1:9" in result.output
