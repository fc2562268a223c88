"""The compiled grid kernels give the numpy code's numbers bit for bit, on thousands of random
poses over a real map (inside, on cell edges, axis-aligned, outside the grid)."""

import numpy as np
import pytest

from navbench.envs.mapworld import grid_kernels
from navbench.envs.mapworld.config import room_of

pytestmark = pytest.mark.skipif(not grid_kernels.AVAILABLE, reason="numba is not installed")


@pytest.fixture(scope="module")
def poses():
    grid = room_of("willow", 0.25, 0.2).obstacles
    rng = np.random.default_rng(7)
    n = 5000
    x, y = rng.uniform(-2.0, 60.0, n), rng.uniform(-2.0, 55.0, n)
    x[:500] = np.round(x[:500] * 10) / 10  # on cell edges (0.1 m cells)
    y[250:750] = np.round(y[250:750] * 10) / 10
    angle = rng.uniform(-np.pi, np.pi, n)
    angle[:100] = np.pi / 2 * rng.integers(0, 4, 100)  # along the axes
    angle[100:200] = np.pi / 4 + np.pi / 2 * rng.integers(0, 4, 100)  # through corners
    return grid, x, y, np.cos(angle), np.sin(angle), rng.uniform(0.0, 0.3, n)


def test_rays_are_the_numpy_codes(poses):
    grid, x, y, dx, dy, _ = poses
    compiled = grid.cast_rays(x, y, dx, dy, 5.0)
    np.testing.assert_array_equal(compiled, grid.cast_rays_numpy(x, y, dx, dy, 5.0))
    assert (compiled < 5.0).mean() > 0.3 and (compiled == 0.0).any()  # hits, and starts inside


@pytest.mark.parametrize("compiled", [True, False])
def test_fans_of_rays_are_the_rays_one_by_one(poses, compiled, monkeypatch):
    monkeypatch.setattr(grid_kernels, "AVAILABLE", compiled)
    grid, x, y, dx, dy, _ = poses
    fans = (dx[:4800].reshape(400, 12), dy[:4800].reshape(400, 12))
    got = grid.cast_fans(x[:400], y[:400], *fans, 5.0)
    origins = (np.repeat(x[:400, None], 12, axis=1), np.repeat(y[:400, None], 12, axis=1))
    one_by_one = grid.cast_rays_numpy(*origins, *fans, 5.0)
    np.testing.assert_array_equal(got, one_by_one)
    assert (got < 5.0).mean() > 0.3


@pytest.mark.parametrize("max_length", [0.3, 0.6, 2.0])
def test_swept_discs_are_the_numpy_codes(poses, max_length):
    """Each compiled disc searches its own step's box, the numpy code a square sized by
    ``max_length`` (up to ~7x the steps here): the same contacts."""
    grid, x, y, dx, dy, length = poses
    compiled = grid.swept_contact(x, y, dx, dy, length, 0.25, max_length)
    reference = grid.swept_contact_numpy(x, y, dx, dy, length, 0.25, max_length)
    np.testing.assert_array_equal(compiled, reference)
    assert np.isfinite(compiled).any() and np.isinf(compiled).any()


@pytest.mark.parametrize("cap", [0.3, 1.25, 4.0])
def test_clearances_are_the_numpy_codes(poses, cap):
    """The compiled search narrowed by the distance transform finds the full search's nearest
    square, whether the bound settles a point at ``cap`` outright or only shrinks its window."""
    grid, x, y, *_ = poses
    compiled = grid.clearance(x, y, cap)  # 5 000 points: spread over numba's threads
    np.testing.assert_array_equal(compiled, grid.clearance_numpy(x, y, cap))
    one_thread = grid.clearance(x[:300], y[:300], cap)  # below PARALLEL_MIN_ROBOTS
    np.testing.assert_array_equal(one_thread, compiled[:300])
    assert ((compiled > 0.0) & (compiled < cap)).any()
    assert (compiled == 0.0).any()
    if cap < 2.0:  # no point of the office is 2 m from every wall and unknown cell
        assert (compiled == cap).any()


@pytest.mark.parametrize("min_distance", [0.0, 3.0, 25.0, 80.0])
@pytest.mark.parametrize("margin", [None, 0.9])
def test_first_spawn_pairs_are_the_numpy_codes(min_distance, margin):
    """The compiled search stops at each row's first valid pair; the numpy code tests them all
    and takes the first: the same pairs, and the same rows without one (80 m: none is). With
    a margin wider than the room's cells were chosen for, many points are not clear."""
    import dataclasses

    from navbench.envs.mapworld.scenarios import PAIRS, _first_pairs, _first_pairs_numpy, in_room

    room = room_of("willow", 0.25, 0.2)
    if margin is not None:
        room = dataclasses.replace(room, margin=margin)
        (ox, oy), res = room.obstacles.origin, room.obstacles.resolution
        x, y = ox + (room.cells[:, 1] + 0.5) * res, oy + (room.cells[:, 0] + 0.5) * res
        assert 0.1 < in_room(room, x, y).mean() < 0.9  # of the room's cell centres
    uniforms = np.random.default_rng(11).random((2000, 6 * PAIRS))
    compiled = _first_pairs(room, uniforms, min_distance)
    reference = _first_pairs_numpy(room, uniforms, min_distance)
    found = reference[2]
    np.testing.assert_array_equal(compiled[2], found)
    for got, wanted in zip(compiled[:2], reference[:2], strict=True):
        np.testing.assert_array_equal(got[found], wanted[found])
    if margin is None:  # every pair far enough apart is in the room: the first one is taken
        assert found.all() if min_distance <= 3.0 else not found.all()
