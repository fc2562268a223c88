"""Where a training step's time goes: named phases, timed only while a profile is recording.

Code marks its phases with ``with phase("env"): ...``; outside :func:`recording` that is a
shared no-op context (a fraction of a microsecond), inside it the phase's wall time is added up.
Times are exclusive: while a phase runs inside another (validation inside logging), the time
counts for the inner one only, so the phases of a block add up to at most its wall time.
``navbench bench train --profile`` prints the result.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any


class _Recorder:
    """Phase totals (seconds by name) and the stack of phases now running."""

    def __init__(self, clock: Callable[[], float]) -> None:
        self.clock = clock
        self.totals: dict[str, float] = {}
        self.stack: list[list[Any]] = []  # [name, time the phase last resumed]

    def _charge(self, now: float) -> None:
        """Add the running phase's time since it last resumed to its total."""
        if self.stack:
            name, since = self.stack[-1]
            self.totals[name] = self.totals.get(name, 0.0) + now - since

    def enter(self, name: str) -> None:
        now = self.clock()
        self._charge(now)  # the outer phase pauses
        self.stack.append([name, now])

    def leave(self) -> None:
        now = self.clock()
        self._charge(now)
        self.stack.pop()
        if self.stack:
            self.stack[-1][1] = now  # the outer phase resumes


class _Null:
    def __enter__(self) -> None:
        return None

    def __exit__(self, *exc: Any) -> None:
        return None


class _Timed:
    __slots__ = ("name", "recorder")

    def __init__(self, name: str, recorder: _Recorder) -> None:
        self.name, self.recorder = name, recorder

    def __enter__(self) -> None:
        self.recorder.enter(self.name)

    def __exit__(self, *exc: Any) -> None:
        self.recorder.leave()


_NULL = _Null()
#: The recording in progress, or None when no profile is on.
_active: _Recorder | None = None


def phase(name: str) -> _Null | _Timed:
    """A context manager timing the phase ``name`` while :func:`recording`, a no-op otherwise."""
    recorder = _active
    return _NULL if recorder is None else _Timed(name, recorder)


@contextmanager
def recording(clock: Callable[[], float] = time.perf_counter) -> Iterator[dict[str, float]]:
    """Record phase times inside the ``with`` block; yields the totals (exclusive seconds per
    phase name, filled in as phases end). ``clock`` is the time source (seconds)."""
    global _active
    previous, _active = _active, _Recorder(clock)
    try:
        yield _active.totals
    finally:
        _active = previous
