"""A training run's metrics on their way to MLflow, kept through a tracking-server outage.

Rows are stamped with the time they were made and sent in batches (one call per run per
flush). When the tracking server does not answer, the rows stay queued and training goes on: a
flush first asks an HTTP server's ``/health`` (two seconds at most), so the loop is not held
up for minutes by the MLflow client's own retries, and while the server is away flushes are
tried less often. Sent rows are dropped batch by batch, and a batch sent twice adds nothing
(MLflow keeps one of identical rows with the same time stamp), so every row reaches MLflow
once. :meth:`MetricBuffer.spool` writes the
unsent rows beside a checkpoint, :meth:`MetricBuffer.load` takes them back on resume.

With ``background=True`` the timed flushes, while the server answers, hand their batches to a
:class:`~navbench.training.metric_writer.MetricWriter` (a child process, started at the first
such flush) and return at once: a paper-setup run spends about 5 % of its time in MLflow's
writes otherwise. Its batches count as sent once it answers; a batch it gives back unsent
(the server went away, the store refused it, the process died) is queued again, with the
batches after it in its flush (sent only if it was stored, so MLflow always holds a prefix
of each run's rows, as in-process), and the flush that follows is the in-process one, which
says why. :meth:`MetricBuffer.flush` sends through a
running writer too, and waits for its answers, so what it returns means the same either way.
"""

from __future__ import annotations

import json
import time
import warnings
from collections.abc import Callable, Iterable
from pathlib import Path

from navbench.atomic import atomic_write_text
from navbench.tracking import MAX_BATCH, Tracker, is_unreachable
from navbench.training.metric_writer import MetricWriter, Row


class MetricBuffer:
    """Per-run metric rows, sent to MLflow in batches.

    A flush happens when ``flush_every`` seconds have passed since the last one or more than
    ``max_rows`` rows wait, and on :meth:`flush`. While the server is away (see
    :meth:`outage_s`) the timed flushes are tried every ``retry_every`` seconds. With
    ``background`` the timed flushes go through a writer process (see the module docstring)
    whenever ``writer_now()`` says so (default: always), the others are in-process;
    :meth:`close` ends it.
    """

    def __init__(
        self,
        tracker: Tracker,
        flush_every: float = 5.0,
        max_rows: int = 5000,
        retry_every: float = 10.0,
        background: bool = False,
        writer_now: Callable[[], bool] | None = None,
    ) -> None:
        self.tracker = tracker
        self.flush_every, self.max_rows, self.retry_every = flush_every, max_rows, retry_every
        self.background = background
        self.writer_now = writer_now or (lambda: True)
        self.writer: MetricWriter | None = None
        self.rows: dict[str, list[Row]] = {}
        self.in_flight: dict[int, tuple[str, list[Row]]] = {}  # the writer's, by ticket
        self.given_back: set[int] = set()  # tickets of in_flight batches that came back unsent
        self.writer_error = ""  # why the writer is no longer used, if it failed
        self.last = time.monotonic()
        self.down_since: float | None = None  # monotonic time of the first failed flush

    @property
    def count(self) -> int:
        """Rows waiting to be sent (queued, or with the writer and not yet answered)."""
        return self._queued() + sum(len(rows) for _, rows in self.in_flight.values())

    def _queued(self) -> int:
        """Rows queued here (not with the writer)."""
        return sum(len(rows) for rows in self.rows.values())

    def add(self, run_id: str, rows: Iterable[tuple[str, float, int]]) -> None:
        """Queue ``(key, value, step)`` rows for ``run_id``, stamped now; flushes if due."""
        now = int(time.time() * 1000)
        self.rows.setdefault(run_id, []).extend((k, float(v), int(s), now) for k, v, s in rows)
        if self.in_flight and not self._take_answers(wait=False):
            self._take_answers(wait=True)  # a batch came back unsent: the rest come back too,
            self._flush_here()  # and the in-process flush finds out why
            return
        wait = self.flush_every if self.down_since is None else self.retry_every
        if time.monotonic() - self.last > wait or (
            self.down_since is None and self._queued() > self.max_rows
        ):
            if self.background and self.down_since is None and self.writer_now():
                # the writer is behind: wait for it (a batch it gave back: in-process, as above)
                if self._queued() > self.max_rows and not self._take_answers(wait=True):
                    self._flush_here()
                    return
                self._hand_to_writer()
            else:
                self._take_answers(wait=True)  # what the writer still has comes first
                self._flush_here()

    def _hand_to_writer(self) -> None:
        """Give every queued row to the writer, in batches, unless some are still with it
        (they are answered first); starts the writer at the first call."""
        if self.in_flight or not self.background:
            return
        self.last = time.monotonic()
        if self.writer is None:
            try:
                self.writer = MetricWriter(self.tracker.uri)
            except OSError as error:  # no process to be had: the flushes stay in-process
                self._stop_writer(f"it could not start: {error}")
                return
        pending, self.rows = self.rows, {}
        try:  # each batch chained to the one before: they land as a prefix, as in-process
            for run_id, rows in pending.items():
                for batch in step_batches(rows):
                    ticket = self.writer.submit(run_id, batch, chained=bool(self.in_flight))
                    self.in_flight[ticket] = (run_id, batch)
        except BaseException:  # an interrupt: every row is queued again, none twice
            self.in_flight, self.rows = {}, pending
            self._stop_writer(kill=True)
            raise

    def _take_answers(self, wait: bool) -> bool:
        """Collect the writer's answers (with ``wait``, every outstanding one); returns
        whether none of them gave a batch back. Once nothing is with the writer, the batches
        it gave back are queued again, in the order they were given and ahead of newer rows.
        A writer that is gone or refused a batch is not used again; an interrupt while
        waiting queues everything it had again and ends it."""
        if self.writer is None:
            return True
        try:
            answers = self.writer.answers(wait=wait)
        except BaseException:
            self._requeue()
            self._stop_writer(kill=True)
            raise
        sent = True
        for ticket, answer in answers:
            if answer.ok:
                del self.in_flight[ticket]
                continue
            sent = False
            self.given_back.add(ticket)
            if not (answer.unreachable or answer.skipped):
                self.background = False
                self.writer_error = answer.error
        if self.given_back and len(self.given_back) == len(self.in_flight):
            self._requeue()
        if not self.background and not self.in_flight:
            self._stop_writer(self.writer_error)
        return sent

    def _requeue(self) -> None:
        """Queue every batch still with the writer again, in ticket order, ahead of newer
        rows (sending a batch twice adds nothing)."""
        back: dict[str, list[Row]] = {}
        for ticket in sorted(self.in_flight):
            run_id, rows = self.in_flight[ticket]
            back.setdefault(run_id, []).extend(rows)
        for run_id, rows in self.rows.items():
            back.setdefault(run_id, []).extend(rows)
        self.rows, self.in_flight, self.given_back = back, {}, set()

    def _stop_writer(self, why: str = "", kill: bool = False) -> None:
        """Stop using the writer (its batches must be answered or queued again): end its
        process, and warn once if it failed (``why``)."""
        self.background = False
        writer, self.writer = self.writer, None
        if writer is not None:
            writer.kill() if kill else writer.close()
        if why:
            warnings.warn(
                f"navbench: the metric writer process stopped ({why}); the training's own "
                "process writes the metrics from here on",
                RuntimeWarning,
                stacklevel=2,
            )

    def close(self) -> None:
        """Wait for the writer's answers and end it (rows it gave back stay queued); later
        flushes are in-process."""
        self.background = False
        self.writer_error = ""
        self._take_answers(wait=True)
        self._stop_writer()

    def flush(self) -> bool:
        """Send everything queued; returns whether nothing is left (False: the server is
        away, the rows stay queued). A writer that is running sends the rows and is waited
        for; what it gives back, or everything without one, is sent in-process."""
        sent = self._take_answers(wait=True)
        if sent and self.background and self.writer is not None and self.down_since is None:
            self._hand_to_writer()
            self._take_answers(wait=True)
        return self._flush_here()

    def _flush_here(self) -> bool:
        """Send everything queued from this process; returns whether nothing is left."""
        self.last = time.monotonic()
        if not self.tracker.answers():  # a quick look first: the client would retry for minutes
            self.down_since = self.down_since or time.monotonic()
            return False
        try:
            for run_id, rows in self.rows.items():
                for batch in step_batches(rows):
                    self.tracker.log_stamped(run_id, batch)
                    del rows[: len(batch)]
        except Exception as error:
            if not is_unreachable(error):
                raise
            if self.down_since is None:
                self.down_since = time.monotonic()
            return False
        self.rows = {}
        self.down_since = None
        return True

    def outage_s(self) -> float:
        """Seconds since the tracking server stopped answering (0 while it answers)."""
        return 0.0 if self.down_since is None else time.monotonic() - self.down_since

    def spool(self, path: Path) -> Path:
        """Write the unsent rows to ``path`` (JSON, atomically); returns it."""
        self._take_answers(wait=True)
        data = {run_id: rows for run_id, rows in self.rows.items() if rows}
        return atomic_write_text(path, json.dumps(data))

    def load(self, path: Path) -> None:
        """Queue the rows a :meth:`spool` wrote to ``path``, before any others."""
        spooled = json.loads(path.read_text())
        for run_id, rows in spooled.items():
            queued = self.rows.get(run_id, [])
            self.rows[run_id] = [(str(k), float(v), int(s), int(t)) for k, v, s, t in rows] + queued


def step_batches(rows: list[Row]) -> list[list[Row]]:
    """``rows`` in batches of at most :data:`~navbench.tracking.MAX_BATCH`, each ending where
    the step changes (unless one step has more rows than that): a batch that lands holds
    whole episodes, so a resume, which logs from the last step MLflow holds, neither leaves
    out nor repeats a row of an episode."""
    batches, start = [], 0
    while start < len(rows):
        end = min(start + MAX_BATCH, len(rows))
        if end < len(rows):
            cut = end
            while cut > start and rows[cut - 1][2] == rows[cut][2]:
                cut -= 1
            end = cut if cut > start else end
        batches.append(rows[start:end])
        start = end
    return batches
