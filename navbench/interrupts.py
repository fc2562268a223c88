"""Work that a Ctrl-C must not cut in half: logging a finished evaluation, say.

Inside :func:`held_interrupt` a first Ctrl-C (SIGINT) is held: the work goes on to its end,
so what it writes is whole, and the caller then stops as asked. A second Ctrl-C stops it at
once (:class:`StoppedHalfDone`), as a user who insists expects.
"""

from __future__ import annotations

import contextlib
import signal
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any


class StoppedHalfDone(KeyboardInterrupt):
    """A second Ctrl-C inside :func:`held_interrupt`: the work stopped part way."""


@dataclass
class Held:
    """What :func:`held_interrupt` held: whether a Ctrl-C came during its block."""

    interrupted: bool = False


@contextlib.contextmanager
def held_interrupt(say: Callable[[str], None], doing: str) -> Iterator[Held]:
    """Hold a first Ctrl-C until the block ends; yields a :class:`Held` whose ``interrupted``
    says whether one came (the caller stops then). ``say`` is told once (``doing`` names the
    work: "logging the evaluation"). A second Ctrl-C raises :class:`StoppedHalfDone` at once.
    Outside the main thread (no signal handlers there) the block runs as it is."""
    held = Held()

    def handler(signum: int, frame: Any) -> None:
        if held.interrupted:
            raise StoppedHalfDone
        held.interrupted = True
        say(f"Ctrl-C: finishing {doing} first (Ctrl-C again to stop at once, half done)")

    try:
        previous = signal.signal(signal.SIGINT, handler)
    except ValueError:  # not the main thread
        yield held
        return
    try:
        yield held
    finally:  # (None: a handler installed outside Python, which cannot be put back)
        signal.signal(signal.SIGINT, signal.default_int_handler if previous is None else previous)
