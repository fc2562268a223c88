"""Fixtures of the training tests."""

import pytest

from navbench.tracking import Tracker


@pytest.fixture
def store(tmp_path):
    """A real local MLflow store and one run in it: (tracker, run id)."""
    tracker = Tracker.connect(None, tmp_path / "runs")
    run_id = tracker.client.create_run(tracker.experiment_id("metrics")).info.run_id
    return tracker, run_id
