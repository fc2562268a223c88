"""navbench ui: it says where the UI is once the UI answers; SIGTERM ends it and everything it
started (mlflow ui runs a server of its own)."""

import os
import queue
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from navbench.serving import answers

NAVBENCH = Path(sys.executable).with_name("navbench")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _listening(port: int) -> bool:
    with socket.socket() as s:
        return s.connect_ex(("127.0.0.1", port)) == 0


def _lines(stream) -> queue.Queue:
    """The lines of ``stream`` as they come, read by a thread (None at the end)."""
    lines: queue.Queue = queue.Queue()

    def read() -> None:
        for line in stream:
            lines.put(line)
        lines.put(None)

    threading.Thread(target=read, daemon=True).start()
    return lines


@pytest.mark.servers
def test_the_ui_says_its_url_once_it_answers_and_sigterm_stops_it_and_its_server(tmp_path):
    port = _free_port()
    env = {k: v for k, v in os.environ.items() if k != "MLFLOW_TRACKING_URI"}
    ui = subprocess.Popen(
        [str(NAVBENCH), "ui", "--port", str(port), "--out", str(tmp_path / "runs")],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        lines = _lines(ui.stdout)
        said = [lines.get(timeout=90)]
        assert said[0].startswith("starting the MLflow UI"), said
        # MLflow's own lines come too; wait as long as navbench lets the UI take to start
        while said[-1] is not None and not said[-1].startswith("MLflow UI for"):
            said.append(lines.get(timeout=300))
        url = f"http://127.0.0.1:{port}"
        assert said[-1] is not None and f"at {url}" in said[-1], said
        # a loaded machine may take seconds to answer a request the UI is already serving
        assert answers(url, timeout_s=15), "navbench ui gave its URL before the UI answered there"
        ui.send_signal(signal.SIGTERM)
        ui.wait(timeout=30)
        deadline = time.monotonic() + 20
        while _listening(port) and time.monotonic() < deadline:
            time.sleep(0.5)
        assert not _listening(port), "the MLflow server outlived navbench ui"
        assert "Warning" not in ui.stderr.read()
    finally:
        if ui.poll() is None:  # a failed check leaves no UI and no MLflow server running
            ui.send_signal(signal.SIGTERM)
            try:
                ui.wait(timeout=30)
            except subprocess.TimeoutExpired:
                ui.kill()


def test_a_port_in_use_is_refused_in_one_line(tmp_path):
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        result = subprocess.run(
            [str(NAVBENCH), "ui", "--port", str(port), "--out", str(tmp_path / "runs")],
            capture_output=True,
            text=True,
            timeout=60,
        )
    assert result.returncode == 2, result.stderr
    assert (
        result.stderr.strip()
        == f"error: --port: http://127.0.0.1:{port} is in use already; pick a free port with --port"
    )
