"""The reactive baseline: a behavioural check of sensors, bearing features and dynamics."""

import subprocess
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "examples"))
from reactive_baseline import success_rate


def test_reactive_controller_crosses_an_empty_room():
    ok, crash = success_rate(obstacles=0, robots=100, seed=500)
    assert ok >= 0.97 and crash <= 0.03


def test_reactive_controller_avoids_most_cylinders_at_100():
    # measured 85 % on 500 robots; a broken sensor or bearing sign drops it far below
    ok, _ = success_rate(obstacles=100, robots=300, seed=10_000)
    assert ok >= 0.7


@pytest.mark.parametrize("robots", ["20"])
def test_example_script_runs(robots):
    script = Path(__file__).resolve().parents[2] / "examples" / "reactive_baseline.py"
    out = subprocess.run(
        [sys.executable, str(script), "--robots", robots],
        capture_output=True,
        text=True,
        check=True,
    )
    assert out.stdout.count("obstacles: success") == 3
