"""The lattice room's queries with walls: the compiled kernels give the numpy composition's
numbers on thousands of random poses, walls and cylinders both hit."""

import numpy as np
import pytest

from navbench.envs import arena, cell_kernels
from navbench.envs.geometry import ObstacleCells

SIZE = (60.0, 45.0)
RANGE = 10.0

pytestmark = pytest.mark.skipif(not cell_kernels.AVAILABLE, reason="numba is not installed")


def _cells(rng, n):
    cells = ObstacleCells(n, *SIZE, 3.0, 1.0, reach=12.0)
    layouts = [rng.uniform(-1.0, 61.0, size=(rng.integers(0, 200), 2)) for _ in range(n)]
    cells.set_obstacles(np.arange(n), layouts)
    return cells


def _both(cells, query, *args):
    cells.compiled = True
    compiled = query(cells, SIZE, *args)
    cells.compiled = False
    reference = query(cells, SIZE, *args)
    cells.compiled = True
    return compiled, reference


def test_readings_are_the_numpy_readings_within_range():
    rng = np.random.default_rng(21)
    n, rays = 400, 12
    cells = _cells(rng, n)
    x, y = rng.uniform(0.0, SIZE[0], n), rng.uniform(0.0, SIZE[1], n)
    x[:20] = 0.0  # on a wall
    angles = rng.uniform(-np.pi, np.pi, (n, rays))
    angles[20:40] = np.linspace(-np.pi, np.pi, rays, endpoint=False)  # along the axes too
    dx, dy = np.cos(angles), np.sin(angles)
    compiled, reference = _both(cells, arena.readings, np.arange(n), x, y, dx, dy, RANGE)
    np.testing.assert_array_equal(np.minimum(compiled, RANGE), np.minimum(reference, RANGE))
    assert compiled.shape == (n, rays) and (reference < RANGE).mean() > 0.2


def test_contact_is_the_numpy_contact():
    rng = np.random.default_rng(22)
    n = 300
    cells = _cells(rng, n)
    points = 5000
    owners = rng.integers(0, n, points)
    px, py = rng.uniform(0.3, SIZE[0] - 0.3, points), rng.uniform(0.3, SIZE[1] - 0.3, points)
    px[:100] = 0.3  # touching the west wall
    psi = rng.uniform(-np.pi, np.pi, points)
    length = rng.uniform(0.0, 0.5, points)
    args = (owners, px, py, np.cos(psi), np.sin(psi), length, 0.3, 0.5)
    compiled, reference = _both(cells, arena.contact, *args)
    np.testing.assert_array_equal(compiled, reference)
    assert (reference[:100] == 0.0).any() and np.isfinite(reference).mean() > 0.05


def test_clearance_is_the_numpy_clearance():
    rng = np.random.default_rng(23)
    n = 300
    cells = _cells(rng, n)
    points = 5000
    owners = rng.integers(0, n, points)
    x, y = rng.uniform(0.0, SIZE[0], points), rng.uniform(0.0, SIZE[1], points)
    compiled, reference = _both(cells, arena.clearance, owners, x, y, 1.5)
    np.testing.assert_array_equal(compiled, reference)
    walls = np.minimum(np.minimum(x, SIZE[0] - x), np.minimum(y, SIZE[1] - y))
    assert (reference == walls).mean() > 0.01 and (reference < walls).mean() > 0.1
