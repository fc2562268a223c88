import numpy as np
import pytest

from navbench.envs import IndoorNavEnv


@pytest.fixture
def empty_room():
    """A single env whose scenarios are given explicitly (no cylinders unless asked)."""

    def make(**params):
        env = IndoorNavEnv(**params)
        return env

    return make


def place(env, start, goal, heading=0.0, speed=0.0, obstacles=()):
    """Reset ``env`` onto an explicit scenario; returns (obs, info)."""
    return env.reset(
        seed=0,
        options={
            "obstacles": np.asarray(obstacles, dtype=float).reshape(-1, 2),
            "start": start,
            "goal": goal,
            "heading": heading,
            "speed": speed,
        },
    )
