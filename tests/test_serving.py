"""Waiting for a local server to answer (navbench ui's MLflow UI), against real processes and a
real HTTP server that starts after the wait began."""

import http.server
import socket
import subprocess
import sys
import threading
import time

import pytest

from navbench.serving import ServerError, answers, run_until_stopped, wait_until_answering


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _sleeper(seconds: float = 60) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-c", f"import time; time.sleep({seconds})"])


def test_the_wait_ends_once_a_server_started_later_answers():
    port = _free_port()
    url = f"http://127.0.0.1:{port}/"
    servers = []

    def serve_later() -> None:
        time.sleep(1.5)
        server = http.server.ThreadingHTTPServer(("127.0.0.1", port), Quiet)
        servers.append(server)
        server.serve_forever()

    threading.Thread(target=serve_later, daemon=True).start()
    child = _sleeper()
    try:
        assert not answers(url)
        waited = wait_until_answering(url, child, timeout_s=30, poll_s=0.1)
        assert waited >= 1.4 and answers(url)  # a 404 is an answer too
    finally:
        child.kill()
        child.wait()
        if servers:
            servers[0].shutdown()
            servers[0].server_close()


class Quiet(http.server.BaseHTTPRequestHandler):
    def do_GET(self) -> None:
        self.send_error(404)

    def log_message(self, format: str, *args: object) -> None:
        pass


def test_a_server_that_exits_first_is_told():
    child = subprocess.Popen([sys.executable, "-c", "raise SystemExit(3)"])
    url = f"http://127.0.0.1:{_free_port()}"
    with pytest.raises(ServerError, match=r"exited \(code 3\) before it answered on http"):
        wait_until_answering(url, child, timeout_s=30, poll_s=0.1)


def test_a_server_that_never_answers_times_out():
    child = _sleeper()
    url = f"http://127.0.0.1:{_free_port()}"
    try:
        with pytest.raises(ServerError, match=r"did not answer on http.* within 0.5 s"):
            wait_until_answering(url, child, timeout_s=0.5, poll_s=0.1)
    finally:
        child.kill()
        child.wait()


def test_what_ready_raises_stops_the_server():
    started = []

    def ready(child) -> None:
        started.append(child)
        raise ServerError("did not answer")

    command = [sys.executable, "-c", "import time; time.sleep(60)"]
    with pytest.raises(ServerError):
        run_until_stopped(command, {}, ready)
    assert started[0].poll() is not None  # stopped and reaped
