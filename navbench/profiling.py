"""Where a training step's time goes: named phases, timed only while a profile is recording.

Code marks its phases with ``with phase("env"): ...``; outside :func:`recording` that is a
shared no-op context (a fraction of a microsecond), inside it the phase's wall time is added up.
``navbench bench train --profile`` prints the result. Phases may nest (the inner time is then
also part of the outer one); the trainer's and the algorithms' phases do not.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

#: The phase totals being recorded (seconds by name), or None when no profile is on.
_totals: dict[str, float] | None = None


class _Null:
    def __enter__(self) -> None:
        return None

    def __exit__(self, *exc: Any) -> None:
        return None


class _Timed:
    __slots__ = ("name", "start", "totals")

    def __init__(self, name: str, totals: dict[str, float]) -> None:
        self.name, self.totals = name, totals

    def __enter__(self) -> None:
        self.start = time.perf_counter()

    def __exit__(self, *exc: Any) -> None:
        elapsed = time.perf_counter() - self.start
        self.totals[self.name] = self.totals.get(self.name, 0.0) + elapsed


_NULL = _Null()


def phase(name: str) -> _Null | _Timed:
    """A context manager timing the phase ``name`` while :func:`recording`, a no-op otherwise."""
    totals = _totals
    return _NULL if totals is None else _Timed(name, totals)


@contextmanager
def recording() -> Iterator[dict[str, float]]:
    """Record phase times inside the ``with`` block; yields the totals (seconds per phase name,
    filled in as phases end)."""
    global _totals
    previous, _totals = _totals, {}
    try:
        yield _totals
    finally:
        _totals = previous
