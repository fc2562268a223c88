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
