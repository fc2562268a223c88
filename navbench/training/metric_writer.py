"""A training run's MLflow metric writes, in a process of their own beside the training loop.

MLflow's stores spend about 0.1 ms of Python a metric row (its SQLAlchemy models), holding the
interpreter's lock all the while: a thread would not take that work off the loop, a process
does. :class:`MetricWriter` starts one child process (``python -m
navbench.training.metric_writer``, on its own session so a Ctrl-C reaches only its parent) and
speaks JSON lines with it. The first line is the tracking URI; then each request is one batch,
``{"run": run_id, "rows": [[key, value, step, ms], ...]}``, answered by ``{"ok": true}`` once
the store has it, or ``{"ok": false, "unreachable": bool, "error": text}``.

A thread of the parent (the pump) sends one request at a time and waits for its answer in a
blocking read, which leaves the interpreter's lock to the loop. A batch that is not answered
``ok`` (the store refused it, the server went away, the child died) comes back to its sender as
unsent; sending it again adds nothing (MLflow keeps one of identical rows). The child ends when
its standard input closes: when the parent closes it, or when the parent dies.
"""

from __future__ import annotations

import json
import os
import queue
import subprocess
import sys
import threading
from dataclasses import dataclass
from typing import IO

from navbench.tracking import MAX_BATCH

#: One row: metric key, value, step, time stamp (ms since the epoch).
Row = tuple[str, float, int, int]


@dataclass(frozen=True)
class Answer:
    """The child's answer to one batch: ``ok`` once the store has it; otherwise whether the
    tracking server did not answer (``unreachable``), whether the child is gone (``gone``),
    and the error's text."""

    ok: bool
    unreachable: bool = False
    gone: bool = False
    error: str = ""


GONE = Answer(ok=False, gone=True, error="the metric writer process ended")


class MetricWriter:
    """Writes metric batches to the store at ``uri`` from a child process (see the module
    docstring). :meth:`submit` returns at once; :meth:`answers` gives back what the child said.
    """

    def __init__(self, uri: str) -> None:
        self.process = subprocess.Popen(
            [sys.executable, "-m", __name__],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            start_new_session=True,
        )
        self._send(f"{json.dumps(uri)}\n")
        self.requests: queue.Queue[tuple[int, str, list[Row]] | None] = queue.Queue()
        self.replies: queue.Queue[tuple[int, Answer]] = queue.Queue()
        self.outstanding = 0  # batches submitted and not yet given back by answers()
        self.tickets = 0
        self.pump = threading.Thread(target=self._pump, name="metric-writer", daemon=True)
        self.pump.start()

    @property
    def pid(self) -> int:
        """The child process's id."""
        return self.process.pid

    def submit(self, run_id: str, rows: list[Row]) -> int:
        """Queue one batch (at most :data:`~navbench.tracking.MAX_BATCH` rows) for ``run_id``;
        returns its ticket, which :meth:`answers` gives back with the child's answer."""
        if len(rows) > MAX_BATCH:
            raise ValueError(f"a batch holds at most {MAX_BATCH} rows, not {len(rows)}")
        self.tickets += 1
        self.outstanding += 1
        self.requests.put((self.tickets, run_id, rows))
        return self.tickets

    def answers(self, wait: bool = False) -> list[tuple[int, Answer]]:
        """The answers that came since the last call, as ``(ticket, answer)``; with ``wait``,
        every outstanding batch's (this blocks until the child has answered them all, or is
        gone)."""
        got = []
        while self.outstanding:
            try:
                got.append(self.replies.get(block=wait))
            except queue.Empty:
                break
            self.outstanding -= 1
        return got

    def close(self, timeout_s: float = 30.0) -> None:
        """Let the child finish the batches it was given, then end it (killed after
        ``timeout_s`` seconds)."""
        self.requests.put(None)
        self.pump.join(timeout_s)
        try:
            if self.process.stdin is not None:
                self.process.stdin.close()
        except OSError:
            pass
        try:
            self.process.wait(timeout_s)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()
        if self.process.stdout is not None:
            self.process.stdout.close()

    def _send(self, text: str) -> None:
        stream = self.process.stdin
        assert stream is not None
        stream.write(text.encode())
        stream.flush()

    def _pump(self) -> None:
        """Send each request and wait for its answer; once the child is gone, answer
        :data:`GONE` for it and for every later request."""
        gone = False
        while (request := self.requests.get()) is not None:
            ticket, run_id, rows = request
            answer = GONE
            if not gone:
                answer = self._exchange(run_id, rows)
                gone = answer.gone
            self.replies.put((ticket, answer))

    def _exchange(self, run_id: str, rows: list[Row]) -> Answer:
        try:
            self._send(json.dumps({"run": run_id, "rows": rows}) + "\n")
            assert self.process.stdout is not None
            line = self.process.stdout.readline()
        except (OSError, ValueError):  # a broken pipe, or a pipe closed by close()
            return GONE
        if not line:
            return GONE
        said = json.loads(line)
        if said["ok"]:
            return Answer(ok=True)
        return Answer(ok=False, unreachable=said["unreachable"], error=said["error"])


def serve(requests: IO[str], replies: IO[str]) -> None:
    """The child's side: read the URI, then answer each batch request (see the module
    docstring) until ``requests`` ends."""
    from navbench.tracking import Tracker, is_unreachable

    uri = json.loads(requests.readline())
    tracker: Tracker | None = None
    while line := requests.readline():
        request = json.loads(line)
        try:
            tracker = tracker or Tracker(uri)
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


if __name__ == "__main__":
    # the answers get standard output's pipe to themselves: anything printed goes to stderr
    answers_out = os.fdopen(os.dup(1), "w")
    os.dup2(2, 1)
    sys.stdout = sys.stderr
    serve(sys.stdin, answers_out)
    os._exit(0)  # every batch is in the store: MLflow's exit handlers would take a second
