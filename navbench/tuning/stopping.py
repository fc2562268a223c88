"""How a sweep stops when asked: SIGTERM (a scheduler, ``kill``) or Ctrl-C.

Each worker's running trial stops its training at the next step with a checkpoint, the trial
fails (so running the sweep again resumes its grid point from there) and the worker takes no
other trial; the parent of ``--workers N`` passes the request on to its workers, waits for
them and starts no new ones. A second request to the parent kills the workers at once (what
they did since their last checkpoint is lost, as with any kill).
"""

from __future__ import annotations

import contextlib
import logging
import signal
import threading
from collections.abc import Iterator, Sequence
from typing import Any

#: Set in a process asked to stop.
STOP = threading.Event()
_SIGNALS = (signal.SIGTERM, signal.SIGINT)


class TrialStoppedError(RuntimeError):
    """The worker was asked to stop; the trial's training stopped at a checkpoint."""


class QuietStops(logging.Filter):
    """Drops optuna's warning and traceback for a trial failed by :class:`TrialStoppedError`
    (and its "failed with value None" line): a stop asked for is no error, and navbench says
    it in one line of its own."""

    def __init__(self) -> None:
        super().__init__()
        self.stopped: set[str] = set()  # "Trial N" of the trials stopped

    def filter(self, record: logging.LogRecord) -> bool:
        """Whether optuna's ``record`` is shown."""
        message = record.getMessage()
        trial = message.split(" failed", 1)[0]
        if record.exc_info and isinstance(record.exc_info[1], TrialStoppedError):
            self.stopped.add(trial)
            return False
        if message.startswith(f"{trial} failed with value") and trial in self.stopped:
            self.stopped.discard(trial)  # its second line: another study's trial N is its own
            return False
        return True


def quiet_stops() -> None:
    """Install :class:`QuietStops` on optuna's trial loop (once a process)."""
    logger = logging.getLogger("optuna.study._optimize")
    if not any(isinstance(f, QuietStops) for f in logger.filters):
        logger.addFilter(QuietStops())


def _install(handler: Any) -> dict[int, Any]:
    """``handler`` for SIGTERM and SIGINT where they are not ignored (a job started in the
    background of a script ignores Ctrl-C; so do its processes); returns what it replaced."""
    previous = {}
    for sig in _SIGNALS:
        with contextlib.suppress(ValueError):  # not the main thread: no handler
            if signal.getsignal(sig) is not signal.SIG_IGN:
                previous[sig] = signal.signal(sig, handler)
    return previous


@contextlib.contextmanager
def stop_when_asked() -> Iterator[None]:
    """In a worker: SIGTERM or Ctrl-C sets :data:`STOP` (again and again: the parent's request
    and the terminal's Ctrl-C may both arrive)."""
    previous = _install(lambda signum, frame: STOP.set())
    try:
        yield
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)


@contextlib.contextmanager
def pass_on_to(processes: Sequence[Any], say: Any) -> Iterator[None]:
    """In the parent of worker ``processes`` (``multiprocessing.Process``): the first request
    sets :data:`STOP` and sends each live worker SIGTERM; a second kills them."""

    def handler(signum: int, frame: Any) -> None:
        if STOP.is_set():
            for p in processes:
                if p.is_alive():
                    p.kill()
            return
        STOP.set()
        say("stopping: each running trial checkpoints and stops (again to kill them now)")
        for p in processes:
            if p.is_alive():
                p.terminate()

    previous = _install(handler)
    try:
        yield
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)
