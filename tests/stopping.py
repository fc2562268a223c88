"""Run a navbench command in a process of its own and stop it as a user would once it has
started its work (Ctrl-C, SIGTERM): its exit status and everything it printed."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

NAVBENCH = Path(sys.executable).with_name("navbench")


def stop_once_started(
    args: list[str], cwd: Path, started: str, stop: int = signal.SIGINT, wait_s: float = 1.0
) -> tuple[int, str]:
    """Run ``navbench ARGS`` in ``cwd`` (no MLFLOW_TRACKING_URI of the caller's), send it
    ``stop`` ``wait_s`` seconds after a line containing ``started`` and wait for it; returns
    its exit status and its whole output (stdout and stderr)."""
    env = {k: v for k, v in os.environ.items() if k != "MLFLOW_TRACKING_URI"}
    env["PYTHONUNBUFFERED"] = "1"
    process = subprocess.Popen(
        [str(NAVBENCH), *args],
        cwd=cwd,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    seen = []
    assert process.stdout is not None
    for line in process.stdout:
        seen.append(line)
        if started in line:
            break
    assert process.poll() is None, "".join(seen)  # still at work when stopped
    time.sleep(wait_s)
    process.send_signal(stop)
    rest, _ = process.communicate(timeout=120)
    return process.returncode, "".join(seen) + rest
