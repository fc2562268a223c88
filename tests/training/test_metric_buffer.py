"""The metric buffer's timed flushes through the writer process: every row reaches a real
sqlite store once and none is sent on the loop's thread; a writer that dies, a store that
refuses and a server that is not there fall back to the in-process flush, losing nothing."""

import itertools
import json
import os
import signal
import time

import pytest

from navbench.tracking import MAX_BATCH, Tracker
from navbench.training.metric_buffer import MetricBuffer, step_batches
from tests.servers import free_port

KEYS = ["episode_return", "success", "collision"]


def _in_process(monkeypatch, tracker):
    """Count the batches the loop's own process sends (they are still sent)."""
    calls = []
    send = tracker.log_stamped

    def log_stamped(run_id, rows):
        calls.append(len(rows))
        send(run_id, rows)

    monkeypatch.setattr(tracker, "log_stamped", log_stamped)
    return calls


def _episodes(buffer, run_id, episodes):
    for episode in episodes:
        buffer.add(run_id, [(key, episode / 7, episode) for key in KEYS])


def _logged_once(tracker, run_id, episodes):
    for key in KEYS:
        steps = [m.step for m in tracker.metric_history(run_id, key)]
        assert sorted(steps) == list(episodes), key


def test_timed_flushes_go_through_the_writer_and_every_row_arrives_once(store, monkeypatch):
    tracker, run_id = store
    sent_here = _in_process(monkeypatch, tracker)
    buffer = MetricBuffer(tracker, flush_every=0.0, background=True)
    _episodes(buffer, run_id, range(1, 201))
    assert buffer.writer is not None and buffer.writer.pid != os.getpid()
    assert buffer.flush() and buffer.count == 0
    buffer.close()
    assert buffer.writer is None and not buffer.background
    _logged_once(tracker, run_id, range(1, 201))
    assert sent_here == []  # not one batch on the loop's thread


def test_a_timed_flush_is_in_process_while_the_writer_is_not_wanted(store, monkeypatch):
    """``writer_now`` is asked at each timed flush (torch on every core: no)."""
    tracker, run_id = store
    sent_here = _in_process(monkeypatch, tracker)
    wanted = [False]
    buffer = MetricBuffer(tracker, flush_every=0.0, background=True, writer_now=lambda: wanted[0])
    _episodes(buffer, run_id, range(1, 11))
    assert buffer.writer is None and sum(sent_here) == 3 * 10
    wanted[0] = True
    _episodes(buffer, run_id, range(11, 21))
    assert buffer.writer is not None and buffer.flush()
    wanted[0] = False
    _episodes(buffer, run_id, range(21, 31))  # the writer stays, unused
    buffer.close()
    _logged_once(tracker, run_id, range(1, 31))
    assert sum(sent_here) == 3 * 20


def test_the_writers_death_costs_no_row(store, monkeypatch):
    tracker, run_id = store
    sent_here = _in_process(monkeypatch, tracker)
    buffer = MetricBuffer(tracker, flush_every=0.0, background=True)
    _episodes(buffer, run_id, range(1, 51))
    assert buffer.flush()
    os.kill(buffer.writer.pid, signal.SIGKILL)
    buffer.writer.process.wait()
    with pytest.warns(RuntimeWarning, match="metric writer process stopped \\(it ended"):
        _episodes(buffer, run_id, range(51, 101))  # handed to a dead writer, given back, resent
        assert buffer.flush() and buffer.count == 0
    assert not buffer.background  # a writer that is gone is not used again
    buffer.close()
    _logged_once(tracker, run_id, range(1, 101))
    assert sum(sent_here) == 3 * 50  # what the dead writer was given, and after, in-process


def test_a_batch_the_store_refuses_raises_its_error_on_the_loops_thread(store):
    tracker, _ = store
    buffer = MetricBuffer(tracker, flush_every=0.0, background=True)
    missing = "f" * 32
    try:
        _episodes(buffer, missing, [1])
        with pytest.raises(Exception, match=missing), pytest.warns(RuntimeWarning, match=missing):
            buffer.flush()
    finally:
        buffer.close()


def test_batches_after_one_that_was_not_stored_are_not_sent(store):
    """A flush's batches land as a prefix, as in-process: a resume logs from the last step
    MLflow holds, so rows stored after a batch that was not would leave that batch out."""
    tracker, run_id = store
    buffer = MetricBuffer(tracker, flush_every=3600.0, max_rows=100, background=True)
    missing = "f" * 32
    try:
        _episodes(buffer, missing, [1])
        _episodes(buffer, run_id, range(1, 41))  # over max_rows: both runs to the writer
        assert len(buffer.in_flight) == 2
        with pytest.raises(Exception, match=missing), pytest.warns(RuntimeWarning, match=missing):
            buffer.flush()
        assert tracker.metric_history(run_id, "success") == []
        assert buffer.count == 3 + 3 * 40  # every row still queued, none lost
    finally:
        buffer.close()


def test_batches_end_where_the_step_changes():
    """A batch that lands holds whole episodes (unless one step has more rows than a batch)."""
    rows = [("k", 0.0, step, 0) for step in range(700) for _ in range(3)]
    batches = step_batches(rows)
    assert [len(batch) for batch in batches] == [999, 999, 102]
    assert [row for batch in batches for row in batch] == rows
    assert all(a[-1][2] != b[0][2] for a, b in itertools.pairwise(batches))
    big = [("k", 0.0, 1, 0)] * (MAX_BATCH + 5) + [("k", 0.0, 2, 0)]
    assert [len(batch) for batch in step_batches(big)] == [MAX_BATCH, 6]


def test_with_no_server_the_rows_wait_and_spool_whole(tmp_path):
    """Nothing listens at the tracking URI: the writer says so, the in-process flush marks the
    outage, and every row stays queued for the checkpoint's spool."""
    tracker = Tracker(f"http://127.0.0.1:{free_port()}")
    buffer = MetricBuffer(tracker, flush_every=0.0, retry_every=600.0, background=True)
    try:
        _episodes(buffer, "r" * 32, [1])  # to the writer
        while buffer.writer.replies.empty():  # given back: the server is not there
            time.sleep(0.01)
        _episodes(buffer, "r" * 32, [2, 3])  # the flush that follows is in-process
        assert buffer.writer.tickets == 1
        assert not buffer.flush()
        assert buffer.outage_s() > 0 and buffer.count == 3 * 3
        started = time.monotonic()
        _episodes(buffer, "r" * 32, range(4, 6))  # no flush while the server is away
        assert time.monotonic() - started < 1.0
        spooled = json.loads(buffer.spool(tmp_path / "unsent.json").read_text())
    finally:
        buffer.close()
    assert sorted(row[2] for row in spooled["r" * 32]) == [s for s in range(1, 6) for _ in KEYS]


def test_a_writer_behind_that_gives_batches_back_is_not_given_more(tmp_path):
    """Over ``max_rows`` while the writer still has a batch (it is starting): the loop waits
    for it; given back (no server), the rows go in-process, not to the writer again."""
    tracker = Tracker(f"http://127.0.0.1:{free_port()}")
    buffer = MetricBuffer(
        tracker, flush_every=3600.0, max_rows=10, retry_every=600.0, background=True
    )
    try:
        buffer.add("r" * 32, [("x", 0.5, step) for step in range(11)])  # to the writer
        buffer.add("r" * 32, [("x", 0.5, step) for step in range(11, 22)])  # it is behind
        assert buffer.writer.tickets == 1 and buffer.outage_s() > 0 and buffer.count == 22
    finally:
        buffer.close()


def test_batches_given_back_are_queued_again_in_the_order_they_were_made(tmp_path):
    """Three batches of one run come back unsent (no server): they are queued again in their
    order, ahead of newer rows, so the in-process sends keep episodes in order."""
    tracker = Tracker(f"http://127.0.0.1:{free_port()}")
    buffer = MetricBuffer(tracker, flush_every=3600.0, max_rows=2000, background=True)
    try:
        buffer.add("r" * 32, [("x", 0.5, step) for step in range(2500)])  # over max_rows
        assert len(buffer.in_flight) == 3  # handed over in three batches
        assert not buffer.flush()
        buffer.add("r" * 32, [("x", 0.5, 2500)])
        spooled = json.loads(buffer.spool(tmp_path / "unsent.json").read_text())
    finally:
        buffer.close()
    assert [row[2] for row in spooled["r" * 32]] == list(range(2501))


def test_a_ctrl_c_while_waiting_for_the_writer_keeps_every_row(store):
    """SIGINT arrives while a flush waits for the writer (still starting): the flush raises
    KeyboardInterrupt, the writer is ended, every row is queued again once, and the next
    flush sends them all in-process."""
    import threading

    tracker, run_id = store
    buffer = MetricBuffer(tracker, flush_every=0.0, background=True)
    _episodes(buffer, run_id, range(1, 31))
    child = buffer.writer.process
    timer = threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            buffer.flush()
    finally:
        timer.cancel()
    assert buffer.writer is None and child.poll() is not None
    assert buffer.in_flight == {} and buffer.count == 30 * len(KEYS)
    assert buffer.flush() and buffer.count == 0
    _logged_once(tracker, run_id, range(1, 31))
