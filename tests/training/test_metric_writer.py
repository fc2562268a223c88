"""The metric writer process: batches reach a real sqlite store from another process (none over
MLflow's limit), a refused batch comes back with the store's error and the batches chained to
it unsent, a writer that died answers "gone"."""

import os
import signal
import time

import pytest

from navbench.tracking import MAX_BATCH
from navbench.training.metric_writer import NOT_SENT, MetricWriter


def _rows(key, steps):
    now = int(time.time() * 1000)
    return [(key, float(step) / 3, step, now) for step in steps]


def test_batches_reach_the_store_from_the_writers_own_process(store):
    tracker, run_id = store
    writer = MetricWriter(tracker.uri)
    try:
        assert writer.pid != os.getpid()
        with pytest.raises(ValueError, match=f"at most {MAX_BATCH} rows"):
            writer.submit(run_id, _rows("a", range(MAX_BATCH + 1)))
        tickets = [writer.submit(run_id, _rows("a", range(k, k + 700))) for k in (0, 700)]
        tickets.append(writer.submit(run_id, _rows("b", [5])))
        got = dict(writer.answers(wait=True))
        assert sorted(got) == tickets and all(answer.ok for answer in got.values())
        assert writer.answers(wait=True) == []  # nothing is outstanding any more
    finally:
        writer.close()
    assert writer.process.returncode == 0
    history = tracker.metric_history(run_id, "a")
    assert sorted((m.step, m.value) for m in history) == [(s, s / 3) for s in range(1400)]
    assert [m.value for m in tracker.metric_history(run_id, "b")] == [5 / 3]


def test_a_batch_the_store_refuses_comes_back_with_its_error(store):
    tracker, run_id = store
    writer = MetricWriter(tracker.uri)
    try:
        writer.submit("0" * 32, _rows("a", [1]))  # no such run
        writer.submit(run_id, _rows("a", [2]))  # the writer goes on after a refusal
        (_, refused), (_, sent) = writer.answers(wait=True)
    finally:
        writer.close()
    assert not refused.ok and not refused.unreachable and not refused.gone
    assert "0" * 32 in refused.error
    assert sent.ok
    assert [m.step for m in tracker.metric_history(run_id, "a")] == [2]


def test_a_chained_batch_is_sent_only_if_the_one_before_it_was_stored(store):
    """The batches of one flush land as a prefix: one after a refused batch is not sent."""
    tracker, run_id = store
    writer = MetricWriter(tracker.uri)
    try:
        writer.submit(run_id, _rows("a", [1]))
        writer.submit(run_id, _rows("a", [2]), chained=True)  # after a stored one: sent
        writer.submit("0" * 32, _rows("a", [3]))  # refused
        writer.submit(run_id, _rows("a", [4]), chained=True)
        writer.submit(run_id, _rows("a", [5]), chained=True)
        writer.submit(run_id, _rows("a", [6]))  # a new flush's first batch
        answers = [answer for _, answer in writer.answers(wait=True)]
    finally:
        writer.close()
    assert [a.ok for a in answers] == [True, True, False, False, False, True]
    assert not answers[2].skipped and answers[3] == answers[4] == NOT_SENT
    assert [m.step for m in tracker.metric_history(run_id, "a")] == [1, 2, 6]


def test_a_writer_whose_process_died_answers_gone_for_every_batch(store):
    tracker, run_id = store
    writer = MetricWriter(tracker.uri)
    try:
        writer.submit(run_id, _rows("a", [1]))
        assert writer.answers(wait=True)[0][1].ok
        os.kill(writer.pid, signal.SIGKILL)
        writer.process.wait()
        writer.submit(run_id, _rows("a", [2]))
        writer.submit(run_id, _rows("a", [3]))
        answers = [answer for _, answer in writer.answers(wait=True)]
    finally:
        writer.close()
    assert [(a.ok, a.gone) for a in answers] == [(False, True), (False, True)]
    assert [m.step for m in tracker.metric_history(run_id, "a")] == [1]


def test_the_writer_runs_this_navbench_whatever_the_working_folder(store, tmp_path, monkeypatch):
    """A folder holding another ``navbench`` (one that cannot be imported) is no matter."""
    tracker, run_id = store
    (tmp_path / "navbench").mkdir()
    (tmp_path / "navbench" / "__init__.py").write_text("raise ImportError('not this one')\n")
    monkeypatch.chdir(tmp_path)
    writer = MetricWriter(tracker.uri)
    try:
        writer.submit(run_id, _rows("a", [1]))
        ((_, answer),) = writer.answers(wait=True)
    finally:
        writer.close()
    assert answer.ok, answer.error


def test_the_writer_ends_with_its_training_process_even_mid_batch(store):
    """The training process is killed (SIGKILL) while its writer retries a write on a locked
    store: the writer ends at once, so no batch of the dead training lands after a resume has
    read what the store holds."""
    import sqlite3
    import subprocess
    import sys
    from pathlib import Path

    tracker, run_id = store
    script = (
        "import sys, time; from navbench.training.metric_writer import MetricWriter; "
        f"w = MetricWriter({tracker.uri!r}); w.submit({run_id!r}, [('a', 1.0, 1, 1)]); "
        "assert w.answers(wait=True)[0][1].ok; print(w.pid, flush=True); sys.stdin.readline(); "
        f"w.submit({run_id!r}, [('a', 2.0, 2, 2)]); time.sleep(300)"
    )
    root = str(Path(__file__).resolve().parents[2])
    training = subprocess.Popen(
        [sys.executable, "-c", script], stdin=subprocess.PIPE, stdout=subprocess.PIPE, cwd=root
    )
    db = sqlite3.connect(tracker.uri.removeprefix("sqlite:///"), isolation_level=None)
    try:
        child = int(training.stdout.readline())  # its first batch is in the store
        db.execute("BEGIN EXCLUSIVE")  # the second waits: sqlite's 5 s, then navbench's retries
        training.stdin.write(b"go\n")
        training.stdin.flush()
        time.sleep(2.0)
        assert _running(child)
        training.kill()
        training.wait()
        deadline = time.monotonic() + 2.0
        while _running(child) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not _running(child)
    finally:
        training.kill()
        if db.in_transaction:
            db.execute("ROLLBACK")
        db.close()
    assert [m.step for m in tracker.metric_history(run_id, "a")] == [1]


def _running(pid):
    """Whether process ``pid`` exists and is not a zombie."""
    try:
        with open(f"/proc/{pid}/stat") as stat:
            return stat.read().rsplit(")", 1)[1].split()[0] != "Z"
    except FileNotFoundError:
        return False
