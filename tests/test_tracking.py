"""The MLflow tracker: a fresh local store shared by processes started together."""

from __future__ import annotations

import multiprocessing
from pathlib import Path

from navbench.tracking import Tracker


def _connect_and_create(out: str, queue: multiprocessing.Queue) -> None:
    try:
        tracker = Tracker.connect(None, Path(out))
        queue.put(tracker.experiment_id("shared"))
    except Exception as error:  # reported to the parent, which fails the test
        queue.put(f"error: {type(error).__name__}: {error}")


def test_processes_started_together_share_one_new_store(tmp_path: Path) -> None:
    # two `navbench train` started at once used to race on MLflow's sqlite migrations
    context = multiprocessing.get_context("spawn")
    queue = context.Queue()
    workers = [
        context.Process(target=_connect_and_create, args=(str(tmp_path), queue)) for _ in range(3)
    ]
    for worker in workers:
        worker.start()
    results = [queue.get(timeout=120) for _ in workers]
    for worker in workers:
        worker.join(timeout=60)
    assert all(not str(r).startswith("error") for r in results), results
    assert len(set(results)) == 1  # one experiment, found by all
    assert (tmp_path / "mlflow.db").exists()


def test_writes_to_a_locked_store_are_retried_other_errors_are_not(monkeypatch) -> None:
    import pytest

    from navbench import tracking

    monkeypatch.setattr(tracking.time, "sleep", lambda seconds: None)
    calls = []

    def busy_twice() -> str:
        calls.append(1)
        if len(calls) <= 2:
            raise RuntimeError("(sqlite3.OperationalError) database is locked")
        return "written"

    assert tracking.when_unlocked(busy_twice) == "written" and len(calls) == 3

    def broken() -> None:
        calls.append(1)
        raise ValueError("no such table: runs")

    calls.clear()
    with pytest.raises(ValueError, match="no such table"):
        tracking.when_unlocked(broken)
    assert len(calls) == 1

    def always_busy() -> None:
        raise RuntimeError("database is locked")

    with pytest.raises(RuntimeError, match="locked"):  # gives up in the end
        tracking.when_unlocked(always_busy)


class _LockedOnce:
    """MLflow's client, whose every read and write first fails with the error a local store
    gives when other processes keep it locked past sqlite's own wait (write contention; a
    single holder of the lock is waited for by MLflow itself, so the fault is injected)."""

    def __init__(self, client) -> None:
        self.client = client
        self.failed: set[str] = set()

    def __getattr__(self, name):
        method = getattr(self.client, name)

        def call(*args, **kwargs):
            if name not in self.failed:
                self.failed.add(name)
                raise RuntimeError("(sqlite3.OperationalError) database is locked")
            return method(*args, **kwargs)

        return call


def test_report_sweep_and_evaluation_calls_survive_a_locked_store(tmp_path: Path, monkeypatch):
    # they called MLflow's client directly and so skipped the tracker's locked-store retry
    from navbench import tracking
    from navbench.reporting.tables import collect
    from navbench.tracking import KIND_TAG
    from navbench.training.run import latest_training_run

    monkeypatch.setattr(tracking.time, "sleep", lambda seconds: None)
    tracker = Tracker.connect(None, tmp_path)
    experiment = tracker.experiment_id("locked")
    run = tracker.start_run(experiment, "td3-train", {KIND_TAG: "train"}, {})
    tracker.set_status(run, "FINISHED")
    baseline = tracker.start_run(experiment, "reactive-evaluate", {KIND_TAG: "baseline"}, {})
    tracker.log_metrics(baseline, [("eval/obstacles_0/none_0/noise_0/success_rate", 1.0, 0)])
    tracker.log_metrics(baseline, [("eval/obstacles_0/none_0/noise_0/episodes", 4.0, 0)])
    tracker.client = _LockedOnce(tracker.client)
    assert [r.label for r in collect(tracker, "locked")] == ["reactive-evaluate"]
    assert latest_training_run(tracker) == run
    tracker.set_tag(run, "navbench.trial_state", "COMPLETE")
    assert tracker.metric_history(baseline, "eval/obstacles_0/none_0/noise_0/episodes")
    assert {"get_experiment_by_name", "search_runs", "search_experiments"} <= tracker.client.failed


def test_a_scheme_an_installed_mlflow_plugin_adds_is_a_tracking_uri(tmp_path, monkeypatch):
    """MLflow plugins add tracking-store schemes through entry points (azureml://, say): the
    fixed list of MLflow's own would refuse them."""
    from navbench.tracking import scheme_problem

    assert scheme_problem("azureml://workspace") is not None
    info = tmp_path / "mlflow_store_plugin-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(
        "Metadata-Version: 2.1\nName: mlflow-store-plugin\nVersion: 0.1\n"
    )
    (info / "entry_points.txt").write_text("[mlflow.tracking_store]\nazureml = plugin:Store\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    assert scheme_problem("azureml://workspace") is None
    assert scheme_problem("postgresql+psycopg://u@h/db") is None and scheme_problem("runs") is None
