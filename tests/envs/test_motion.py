"""The compiled end of a step is the numpy one, bit for bit."""

import numpy as np
import pytest

from navbench.envs import motion
from navbench.envs.motion import Motion, advance, advance_numpy

pytestmark = pytest.mark.skipif(not motion.AVAILABLE, reason="numba is not installed")


def test_compiled_steps_end_where_the_numpy_ones_do():
    rng = np.random.default_rng(5)
    n = 2000
    idx = rng.permutation(2 * n)[:n]
    position = rng.uniform(0, 10, (2 * n, 2))
    psi = rng.uniform(-np.pi, np.pi, n)
    v = rng.uniform(0, 1, n)
    v[:50] = 0.0  # standing still
    length = v * 0.5
    ux, uy = np.cos(psi), np.sin(psi)
    contact = np.where(rng.random(n) < 0.5, np.inf, rng.uniform(0, 0.6, n))
    contact[50:100] = 0.0  # touching already
    gx = position[idx, 0] + rng.uniform(-1, 1, n)
    gy = position[idx, 1] + rng.uniform(-1, 1, n)
    gx[100:150], gy[100:150] = position[idx[100:150], 0], position[idx[100:150], 1]  # at it
    reach_first = slice(150, 200)  # the goal exactly where the contact is: success wins
    gx[reach_first] = position[idx[reach_first], 0] + ux[reach_first] * 0.3
    gy[reach_first] = position[idx[reach_first], 1] + uy[reach_first] * 0.3
    outcomes = []
    for move in (advance, advance_numpy):
        state = Motion(position.copy(), np.zeros(2 * n), np.full(2 * n, 9.0))
        flags = move(state, idx, (psi, v, ux, uy, length), contact, (gx, gy), 0.1)
        outcomes.append((state, flags))
    (got, got_flags), (want, want_flags) = outcomes
    for a, b in zip(got_flags, want_flags, strict=True):
        np.testing.assert_array_equal(a, b)
    for a, b in (
        (got.position, want.position),
        (got.heading, want.heading),
        (got.speed, want.speed),
    ):
        np.testing.assert_array_equal(a, b)
    success, collision = got_flags
    assert success.any() and collision.any() and not (success & collision).any()
    assert success[100:150].all()


def test_a_robot_named_twice_and_a_nan_contact_end_as_numpy_s_do():
    """numpy reads every start before it writes (the last write wins) and its minimum keeps a
    NaN: so does the kernel."""
    idx = np.array([0, 0, 1])
    step = (np.zeros(3), np.full(3, 1.0), np.ones(3), np.zeros(3), np.array([0.1, 0.2, 0.3]))
    contact = np.array([np.inf, np.inf, np.nan])
    goal = (np.full(3, 50.0), np.full(3, 50.0))
    ends = []
    for move in (advance, advance_numpy):
        state = Motion(np.zeros((2, 2)) + 1.0, np.zeros(2), np.zeros(2))
        flags = move(state, idx, step, contact, goal, 0.1)
        ends.append((state.position, flags))
    np.testing.assert_array_equal(ends[0][0], ends[1][0])
    assert ends[0][0][0, 0] == 1.2 and np.isnan(ends[0][0][1]).all()
    for a, b in zip(ends[0][1], ends[1][1], strict=True):
        np.testing.assert_array_equal(a, b)
