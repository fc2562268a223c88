"""A training run's metrics on their way to MLflow, kept through a tracking-server outage.

Rows are stamped with the time they were made and sent in batches (one call per run per
flush). When the tracking server does not answer, the rows stay queued and training goes on: a
flush first asks an HTTP server's ``/health`` (two seconds at most), so the loop is not held
up for minutes by the MLflow client's own retries, and while the server is away flushes are
tried less often. Sent rows are dropped batch by batch, and a batch sent twice adds nothing
(MLflow keeps one of identical rows with the same time stamp), so every row reaches MLflow
once. :meth:`MetricBuffer.spool` writes the
unsent rows beside a checkpoint, :meth:`MetricBuffer.load` takes them back on resume.
"""

from __future__ import annotations

import json
import time
from collections.abc import Iterable
from pathlib import Path

from navbench.atomic import atomic_write_text
from navbench.tracking import MAX_BATCH, Tracker, is_unreachable

#: One queued row: metric key, value, step, time stamp (ms since the epoch).
Row = tuple[str, float, int, int]


class MetricBuffer:
    """Per-run metric rows, sent to MLflow in batches.

    A flush happens when ``flush_every`` seconds have passed since the last one or more than
    ``max_rows`` rows wait, and on :meth:`flush`. While the server is away (see
    :meth:`outage_s`) the timed flushes are tried every ``retry_every`` seconds.
    """

    def __init__(
        self,
        tracker: Tracker,
        flush_every: float = 5.0,
        max_rows: int = 5000,
        retry_every: float = 10.0,
    ) -> None:
        self.tracker = tracker
        self.flush_every, self.max_rows, self.retry_every = flush_every, max_rows, retry_every
        self.rows: dict[str, list[Row]] = {}
        self.last = time.monotonic()
        self.down_since: float | None = None  # monotonic time of the first failed flush

    @property
    def count(self) -> int:
        """Rows waiting to be sent."""
        return sum(len(rows) for rows in self.rows.values())

    def add(self, run_id: str, rows: Iterable[tuple[str, float, int]]) -> None:
        """Queue ``(key, value, step)`` rows for ``run_id``, stamped now; flushes if due."""
        now = int(time.time() * 1000)
        self.rows.setdefault(run_id, []).extend((k, float(v), int(s), now) for k, v, s in rows)
        wait = self.flush_every if self.down_since is None else self.retry_every
        if time.monotonic() - self.last > wait or (
            self.down_since is None and self.count > self.max_rows
        ):
            self.flush()

    def flush(self) -> bool:
        """Send everything queued; returns whether nothing is left (False: the server is
        away, the rows stay queued)."""
        self.last = time.monotonic()
        if not self.tracker.answers():  # a quick look first: the client would retry for minutes
            self.down_since = self.down_since or time.monotonic()
            return False
        try:
            for run_id, rows in self.rows.items():
                while rows:
                    self.tracker.log_stamped(run_id, rows[:MAX_BATCH])
                    del rows[:MAX_BATCH]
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
        data = {run_id: rows for run_id, rows in self.rows.items() if rows}
        return atomic_write_text(path, json.dumps(data))

    def load(self, path: Path) -> None:
        """Queue the rows a :meth:`spool` wrote to ``path``, before any others."""
        spooled = json.loads(path.read_text())
        for run_id, rows in spooled.items():
            queued = self.rows.get(run_id, [])
            self.rows[run_id] = [(str(k), float(v), int(s), int(t)) for k, v, s, t in rows] + queued
