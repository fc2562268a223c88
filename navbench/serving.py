"""A local server run as a child process (``navbench ui``: the MLflow UI): the wait until it
answers over HTTP, and its whole process group stopped on Ctrl-C or SIGTERM."""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import time
from collections.abc import Callable

#: How long a starting server may take to answer (the MLflow UI took 42 s on a loaded machine).
STARTUP_TIMEOUT_S = 300.0


class ServerError(RuntimeError):
    """The server exited before it answered, or did not answer in time (one line)."""


def port_in_use(port: int, host: str = "127.0.0.1") -> bool:
    """Whether something already accepts connections on ``host:port``."""
    with socket.socket() as sock:
        sock.settimeout(1.0)
        return sock.connect_ex((host, port)) == 0


def answers(url: str, timeout_s: float = 2.0) -> bool:
    """Whether an HTTP GET of ``url`` gets a response (of any status) within ``timeout_s``;
    proxies are not used (the server is local)."""
    import http.client
    import urllib.error
    import urllib.request

    opener = urllib.request.build_opener(urllib.request.ProxyHandler({}))
    try:
        with opener.open(url, timeout=timeout_s):
            return True
    except urllib.error.HTTPError:
        return True  # an error status is an answer too
    except (OSError, http.client.HTTPException):
        return False


def wait_until_answering(
    url: str,
    child: subprocess.Popen[bytes],
    timeout_s: float = STARTUP_TIMEOUT_S,
    poll_s: float = 0.5,
) -> float:
    """Poll ``url`` until it answers (:func:`answers`) and return the seconds waited; raises
    :class:`ServerError` if ``child`` (the server's process) exits first or ``timeout_s``
    pass."""
    start = time.monotonic()
    while True:
        code = child.poll()
        if code is not None:
            raise ServerError(f"exited (code {code}) before it answered on {url}")
        if answers(url, timeout_s=min(2.0, timeout_s)):
            return time.monotonic() - start
        if time.monotonic() - start > timeout_s:
            raise ServerError(f"did not answer on {url} within {timeout_s:g} s")
        time.sleep(poll_s)


def run_until_stopped(
    command: list[str],
    env: dict[str, str],
    ready: Callable[[subprocess.Popen[bytes]], object] | None = None,
) -> int:
    """Run ``command`` in a process group of its own until it ends or navbench gets Ctrl-C or
    SIGTERM; ``ready(child)`` runs first (waiting for it to answer, say; what it raises is
    raised). Then the whole group is stopped (MLflow's UI starts a server of its own), so
    nothing is left behind. Returns the exit status (0 when stopped by the user)."""
    child = subprocess.Popen(command, env=env, start_new_session=True)

    def stop(signum: int, frame: object) -> None:
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, stop)
    try:
        if ready is not None:
            ready(child)
        return child.wait()
    except KeyboardInterrupt:
        return 0
    finally:
        stop_group(child)
        signal.signal(signal.SIGTERM, previous)


def stop_group(child: subprocess.Popen[bytes]) -> None:
    """SIGTERM the process group of ``child`` (SIGKILL after 10 s) and reap ``child``."""
    with contextlib.suppress(ProcessLookupError):
        os.killpg(child.pid, signal.SIGTERM)
    try:
        child.wait(timeout=10)
    except subprocess.TimeoutExpired:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(child.pid, signal.SIGKILL)
        child.wait()
