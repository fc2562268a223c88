"""The compiled observation is the numpy one, bit for bit (signs of zero included)."""

import numpy as np
import pytest

from navbench.envs import sensing
from navbench.envs.sensing import Scales, SensedState, observe, observe_numpy

pytestmark = pytest.mark.skipif(not sensing.AVAILABLE, reason="numba is not installed")


def _inputs(n: int, rays: int, seed: int):
    rng = np.random.default_rng(seed)
    idx = rng.permutation(2 * n)[:n]  # some rows of a larger env, in any order
    x, y = rng.uniform(0, 60, n), rng.uniform(0, 60, n)
    psi = rng.uniform(-np.pi, np.pi, n)
    gx, gy = rng.uniform(0, 60, n), rng.uniform(0, 60, n)
    gx[:20], gy[:20] = x[:20], y[:20]  # at the goal: distance 0
    readings = rng.uniform(0.0, 4.0, (n, rays))
    readings[:, :2] = 4.0  # nothing within range
    nearest = rng.uniform(0.0, 3.0, n)
    nearest[20:40] = 0.25  # touching: clearance exactly 0
    speed = rng.uniform(0.0, 1.0, n)
    noise = rng.standard_normal((n, rays)) * 3  # pushes readings past both ends
    readings[40:60, 2], noise[40:60, 2] = -0.0, -0.0  # a tie of signed zeros: numpy's is +0
    return idx, (x, y, np.cos(psi), np.sin(psi)), (gx, gy), readings, nearest, speed, noise


@pytest.mark.parametrize("noise_std", [0.0, 0.1])
def test_compiled_observation_rows_are_the_numpy_ones(noise_std):
    n, rays = 500, 12
    idx, pose, goal, readings, nearest, speed, noise = _inputs(n, rays, seed=int(noise_std * 10))
    scales = Scales(4.0, 80.0, 1.0, 0.25, 1.5, noise_std)
    states = []
    for fill in (observe, observe_numpy):
        state = SensedState(
            np.full((2 * n, rays + 4), 7.0, np.float32), np.full(2 * n, 7.0), np.full(2 * n, 7.0)
        )
        fill(state, idx, pose, goal, readings, nearest, speed, noise, scales)
        states.append(state)
    for got, want in zip(
        (states[0].obs, states[0].distance, states[0].clearance),
        (states[1].obs, states[1].distance, states[1].clearance),
        strict=True,
    ):
        np.testing.assert_array_equal(got, want)
        np.testing.assert_array_equal(np.signbit(got), np.signbit(want))
    untouched = np.setdiff1d(np.arange(2 * n), idx)
    assert (states[0].obs[untouched] == 7.0).all()
    assert (states[0].clearance[idx][20:40] == 0.0).all() and (
        states[0].distance[idx][:20] == 0
    ).all()
    if noise_std:
        ranged = states[0].obs[idx, :rays]
        assert (ranged == 0.0).any() and (ranged == 1.0).any()
