"""navbench ui: SIGTERM ends it and everything it started (mlflow ui runs a server of its own)."""

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

NAVBENCH = Path(sys.executable).with_name("navbench")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _listening(port: int) -> bool:
    with socket.socket() as s:
        return s.connect_ex(("127.0.0.1", port)) == 0


def test_sigterm_stops_the_ui_and_its_server(tmp_path):
    port = _free_port()
    env = {k: v for k, v in os.environ.items() if k != "MLFLOW_TRACKING_URI"}
    ui = subprocess.Popen(
        [str(NAVBENCH), "ui", "--port", str(port), "--out", str(tmp_path / "runs")],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 90
    while not _listening(port) and time.monotonic() < deadline:
        time.sleep(0.5)
    assert _listening(port), "the MLflow UI never came up"
    ui.send_signal(signal.SIGTERM)
    ui.wait(timeout=30)
    deadline = time.monotonic() + 20
    while _listening(port) and time.monotonic() < deadline:
        time.sleep(0.5)
    assert not _listening(port), "the MLflow server outlived navbench ui"
    assert "Warning" not in ui.stderr.read()
