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
