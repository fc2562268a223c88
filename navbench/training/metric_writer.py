"""A training run's MLflow metric writes, in a process of their own beside the training loop.

MLflow's stores spend about 0.1 ms of Python a metric row (its SQLAlchemy models), holding the
interpreter's lock all the while: a thread would not take that work off the loop, a process
does. :class:`MetricWriter` starts one child process (this module's :func:`main`, on its own
session so a Ctrl-C reaches only its parent, ended by the kernel if its parent dies) and
speaks JSON lines with it. The first line holds the tracking URI and the parent's process id;
then each request is one batch, ``{"run": run_id, "rows": [[key, value, step, ms], ...]}``,
answered by ``{"ok": true}`` once the store has it, or ``{"ok": false, "unreachable": bool,
"error": text}``.

A thread of the parent (the pump) sends one request at a time and waits for its answer in a
blocking read, which leaves the interpreter's lock to the loop. A batch that is not answered
``ok`` (the store refused it, the server went away, the child died) comes back to its sender as
unsent; sending it again adds nothing (MLflow keeps one of identical rows). A batch submitted
``chained`` is sent only if the one before it was stored (else it comes back
:data:`NOT_SENT`), so the batches of one flush land as a prefix, in order: a resume reads the
last step MLflow holds and logs from there. The child ends when its standard input closes:
when the parent closes it, or when the parent dies.
"""

from __future__ import annotations

import contextlib
import json
import os
import queue
import subprocess
import sys
import tempfile
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import IO

from navbench.tracking import MAX_BATCH

#: One row: metric key, value, step, time stamp (ms since the epoch).
Row = tuple[str, float, int, int]


@dataclass(frozen=True)
class Answer:
    """The child's answer to one batch: ``ok`` once the store has it; otherwise whether the
    tracking server did not answer (``unreachable``), whether the child is gone (``gone``),
    whether it was not sent because the batch it follows was not stored (``skipped``), and
    the error's text."""

    ok: bool
    unreachable: bool = False
    gone: bool = False
    skipped: bool = False
    error: str = ""


GONE = Answer(ok=False, gone=True, error="it ended")
#: The answer to a chained batch whose predecessor was not stored: it was not sent.
NOT_SENT = Answer(ok=False, skipped=True, error="not sent: the batch before it was not stored")


class MetricWriter:
    """Writes metric batches to the store at ``uri`` from a child process (see the module
    docstring). :meth:`submit` returns at once; :meth:`answers` gives back what the child said.
    """

    def __init__(self, uri: str) -> None:
        root = str(Path(__file__).resolve().parents[2])  # this navbench, whatever the cwd
        code = f"import sys; sys.path.insert(0, {root!r}); import {__name__} as m; m.main()"
        self.errors = tempfile.TemporaryFile()  # noqa: SIM115 (the child's stderr, kept with it)
        self.process = subprocess.Popen(
            [sys.executable, "-c", code],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=self.errors,
            start_new_session=True,  # a Ctrl-C reaches the training, not the writes
        )
        self.requests: queue.Queue[tuple[int, str, list[Row], bool] | None] = queue.Queue()
        self.replies: queue.Queue[tuple[int, Answer]] = queue.Queue()
        self.pending: set[int] = set()  # tickets submitted and not yet given back
        self.tickets = 0
        try:
            self._send(json.dumps({"uri": uri, "parent": os.getpid()}) + "\n")
        except OSError:
            self.kill()
            raise
        self.pump = threading.Thread(target=self._pump, name="metric-writer", daemon=True)
        self.pump.start()

    @property
    def pid(self) -> int:
        """The child process's id."""
        return self.process.pid

    def submit(self, run_id: str, rows: list[Row], chained: bool = False) -> int:
        """Queue one batch (at most :data:`~navbench.tracking.MAX_BATCH` rows) for ``run_id``,
        to be sent only if the batch submitted before it was stored if ``chained``; returns its
        ticket, which :meth:`answers` gives back with the child's answer."""
        if len(rows) > MAX_BATCH:
            raise ValueError(f"a batch holds at most {MAX_BATCH} rows, not {len(rows)}")
        self.tickets += 1
        self.pending.add(self.tickets)
        self.requests.put((self.tickets, run_id, rows, chained))
        return self.tickets

    def answers(self, wait: bool = False) -> list[tuple[int, Answer]]:
        """The answers that came since the last call, as ``(ticket, answer)``; with ``wait``,
        every outstanding batch's (this blocks until the child has answered them all, or is
        gone: a pump thread that died answers :data:`GONE` for what it had)."""
        got = []
        while self.pending:
            try:
                ticket, answer = (
                    self.replies.get(timeout=0.5) if wait else self.replies.get_nowait()
                )
            except queue.Empty:
                if not wait:
                    break
                if not self.pump.is_alive() and self.replies.empty():
                    got += [(ticket, self._gone()) for ticket in sorted(self.pending)]
                    self.pending.clear()
                continue
            self.pending.discard(ticket)
            got.append((ticket, answer))
        return got

    def close(self, timeout_s: float = 30.0) -> None:
        """Let the child finish the batches it was given and end it; a child still busy after
        ``timeout_s`` seconds is killed."""
        self.requests.put(None)
        self.pump.join(timeout_s)
        try:
            if self.process.stdin is not None:
                self.process.stdin.close()
            self.process.wait(timeout_s)
        except (OSError, subprocess.TimeoutExpired):
            pass
        self.kill()

    def kill(self) -> None:
        """End the child now (what it was writing is rolled back or done) and close its pipes."""
        if self.process.poll() is None:
            self.process.kill()
        self.process.wait()
        for stream in (self.process.stdin, self.process.stdout):
            if stream is not None:
                with contextlib.suppress(OSError):
                    stream.close()
        self.errors.close()

    def _gone(self) -> Answer:
        """:data:`GONE`, with the last of what the child wrote to stderr, if anything."""
        try:
            self.errors.seek(0)
            said = self.errors.read().decode(errors="replace").strip().splitlines()
        except (OSError, ValueError):
            said = []
        return GONE if not said else Answer(ok=False, gone=True, error=f"{GONE.error}: {said[-1]}")

    def _send(self, text: str) -> None:
        stream = self.process.stdin
        assert stream is not None
        stream.write(text.encode())
        stream.flush()

    def _pump(self) -> None:
        """Send each request and wait for its answer; answer :data:`NOT_SENT` for a chained
        request after one that was not stored, and once the child is gone, :data:`GONE` for
        every request."""
        gone = stored = False
        while (request := self.requests.get()) is not None:
            ticket, run_id, rows, chained = request
            if gone:
                answer = self._gone()
            elif chained and not stored:
                answer = NOT_SENT
            else:
                answer = self._exchange(run_id, rows)
            gone, stored = answer.gone, answer.ok
            self.replies.put((ticket, answer))

    def _exchange(self, run_id: str, rows: list[Row]) -> Answer:
        """Send one batch and read the child's answer (:meth:`_gone`'s if it cannot be had)."""
        try:
            self._send(json.dumps({"run": run_id, "rows": rows}) + "\n")
            assert self.process.stdout is not None
            said = json.loads(self.process.stdout.readline())
            if said["ok"]:
                return Answer(ok=True)
            return Answer(ok=False, unreachable=bool(said["unreachable"]), error=str(said["error"]))
        except Exception:  # a broken or closed pipe, an end of file, a line that is not ours
            return self._gone()


def serve(requests: IO[str], replies: IO[str]) -> None:
    """The child's side: read the URI, then answer each batch request (see the module
    docstring) until ``requests`` ends."""
    from navbench.tracking import Tracker, is_unreachable

    first = json.loads(requests.readline())
    _die_with(first["parent"])
    tracker: Tracker | None = None
    while line := requests.readline():
        request = json.loads(line)
        try:
            tracker = tracker or Tracker(first["uri"])
            if not tracker.answers():  # the client would retry for minutes
                said = {"ok": False, "unreachable": True, "error": "the server did not answer"}
            else:
                rows = [(str(k), float(v), int(s), int(t)) for k, v, s, t in request["rows"]]
                tracker.log_stamped(request["run"], rows)
                said = {"ok": True}
        except Exception as error:
            text = f"{type(error).__name__}: {error}"
            said = {"ok": False, "unreachable": is_unreachable(error), "error": text}
        try:
            replies.write(json.dumps(said) + "\n")
            replies.flush()
        except OSError:  # the parent is gone
            return


def _die_with(parent: int) -> None:
    """End this process when ``parent`` ends (Linux: the kernel's parent-death signal), so
    that no batch of a killed training lands after a resume has read what MLflow holds; exit
    now if ``parent`` is already gone."""
    if sys.platform.startswith("linux"):
        import ctypes
        import signal

        with contextlib.suppress(OSError, AttributeError):
            ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    if os.getppid() != parent:
        os._exit(0)


def main() -> None:
    """The child process: answers get standard output's pipe to themselves (anything else
    printed goes to stderr), and it exits without MLflow's exit handlers (a second's work)."""
    answers_out = os.fdopen(os.dup(1), "w")
    os.dup2(2, 1)
    sys.stdout = sys.stderr
    serve(sys.stdin, answers_out)
    os._exit(0)
