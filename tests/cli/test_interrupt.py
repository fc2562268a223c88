"""Ctrl-C during training: a checkpoint is saved and the exit status says it did not finish."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from tests.tiny_specs import tiny_spec

NAVBENCH = Path(sys.executable).with_name("navbench")


@pytest.mark.parametrize("stop", [signal.SIGINT, signal.SIGTERM])
def test_ctrl_c_saves_a_checkpoint_and_exits_130(tmp_path, stop):
    # it exited 0, so `navbench train ... && navbench evaluate latest` evaluated an older run;
    # a SIGTERM (a scheduler, `kill`) was answered with "Ctrl-C again to abort"
    spec = tmp_path / "long.yaml"
    spec.write_text(yaml.safe_dump(tiny_spec(100_000, 0, 3, "interrupt")))
    env = {k: v for k, v in os.environ.items() if k != "MLFLOW_TRACKING_URI"}
    env["PYTHONUNBUFFERED"] = "1"
    process = subprocess.Popen(
        [str(NAVBENCH), "train", str(spec), "--out", str(tmp_path / "runs")],
        cwd=tmp_path,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    seen = []
    for line in process.stdout:  # wait until training has started
        seen.append(line)
        if line.startswith("training td3"):
            break
    time.sleep(1.0)
    process.send_signal(stop)
    rest, _ = process.communicate(timeout=120)
    output = "".join(seen) + rest
    assert process.returncode == 130, output
    assert list((tmp_path / "runs").glob("checkpoints/*/trainer.pt")), output
    assert "--resume" in output
    said = "terminated: stopping after this step" if stop == signal.SIGTERM else "Ctrl-C again"
    assert said in output and ("Ctrl-C" in output) == (stop == signal.SIGINT), output


def test_ctrl_c_during_an_evaluation_says_nothing_was_logged_and_leaves_no_run(tmp_path):
    """Seen in a walk: a stopped evaluation's last line was its progress, and a baseline's
    own run (made for its results) stayed RUNNING and empty in the store."""
    from navbench.tracking import Tracker

    env = {k: v for k, v in os.environ.items() if k != "MLFLOW_TRACKING_URI"}
    env["PYTHONUNBUFFERED"] = "1"
    command = [str(NAVBENCH), "evaluate", "--algo", "reactive", "--episodes", "100000"]
    process = subprocess.Popen(
        [*command, "--obstacles", "0", "--runs", str(tmp_path / "runs")],
        cwd=tmp_path,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    seen = []
    for line in process.stdout:  # wait until the episodes are being played
        seen.append(line)
        if line.startswith("reactive: 0 obst."):
            break
    time.sleep(1.0)
    process.send_signal(signal.SIGINT)
    rest, _ = process.communicate(timeout=120)
    output = "".join(seen) + rest
    assert process.returncode == 130, output
    assert "evaluate stopped (Ctrl-C): nothing logged to MLflow or written" in output
    tracker = Tracker.connect(None, tmp_path / "runs", create=False)
    runs = [r for e in tracker.experiments() for r in tracker.search_runs([e.experiment_id])]
    assert runs == []  # the baseline's run, empty, is gone
