"""The compiled ray casting of the lattice room's cells against the numpy traversal: the same
distances bit for bit within the sensor's range, on thousands of random rays, on lattice
layouts (one cylinder per cell) and on random ones (several per cell)."""

import math

import numpy as np
import pytest

from navbench.envs import cell_kernels
from navbench.envs import cell_rays as geometry_rays
from navbench.envs.geometry import ObstacleCells

pytestmark = pytest.mark.skipif(not cell_kernels.AVAILABLE, reason="numba is not installed")
RANGE = 10.0


def _both(cells, robots, ox, oy, dx, dy):
    """The compiled and the numpy casts of the same rays."""
    cells.compiled = True
    compiled = cells.cast_rays(robots, ox, oy, dx, dy, RANGE)
    cells.compiled = False
    reference = cells.cast_rays(robots, ox, oy, dx, dy, RANGE)
    cells.compiled = True
    return compiled, reference


def _rays(rng, n, per_robot, size=60.0):
    ox = rng.uniform(0.3, size - 0.3, size=(n, 1))
    oy = rng.uniform(0.3, size - 0.3, size=(n, 1))
    angles = rng.uniform(-math.pi, math.pi, size=(n, per_robot))
    angles[:, :4] = [0.0, math.pi / 2, math.pi, -math.pi / 2]  # along the grid's axes too
    return ox, oy, np.cos(angles), np.sin(angles)


def _agree(compiled, reference):
    within = (compiled <= RANGE) | (reference <= RANGE)
    assert within.mean() > 0.3  # the check covers many hits
    np.testing.assert_array_equal(compiled[within], reference[within])  # bit for bit
    assert (compiled[~within] > RANGE).all() and (reference[~within] > RANGE).all()


def test_lattice_layouts_cast_the_numpy_distances_bit_for_bit():
    rng = np.random.default_rng(11)
    n = 300
    cells = ObstacleCells(n, 60.0, 60.0, 3.0, 1.0, reach=12.0)
    sites = np.stack(np.meshgrid(np.arange(20) * 3 + 1.5, np.arange(20) * 3 + 1.5, indexing="ij"))
    sites = sites.reshape(2, -1).T
    shape = cells.lattice_shape(sites)
    assert shape == (20, 20)
    occupied = rng.random((n, len(sites))) < rng.uniform(0.1, 0.5, size=(n, 1))
    cells.set_lattice(np.arange(n), occupied, sites, shape)
    robots = np.arange(n)[:, None]
    _agree(*_both(cells, robots, *_rays(rng, n, 12)))


def test_random_layouts_with_several_cylinders_per_cell_agree_too():
    rng = np.random.default_rng(12)
    n = 120
    cells = ObstacleCells(n, 60.0, 60.0, 3.0, 1.0, reach=12.0)
    layouts = [rng.uniform(-1.0, 61.0, size=(rng.integers(50, 300), 2)) for _ in range(n)]
    cells.set_obstacles(np.arange(n), layouts)
    assert cells.slots > 1
    _agree(*_both(cells, np.arange(n)[:, None], *_rays(rng, n, 40)))


@pytest.mark.parametrize("cap", [0.5, 1.25, 3.0])
def test_compiled_clearance_is_the_numpy_clearance_bit_for_bit(cap):
    rng = np.random.default_rng(13)
    n = 200
    cells = ObstacleCells(n, 60.0, 60.0, 3.0, 1.0, reach=12.0)
    layouts = [rng.uniform(-1.0, 61.0, size=(rng.integers(0, 250), 2)) for _ in range(n)]
    cells.set_obstacles(np.arange(n), layouts)
    owners = rng.integers(0, n, 5000)
    px, py = rng.uniform(0.0, 60.0, 5000), rng.uniform(0.0, 60.0, 5000)
    cells.compiled = True
    compiled = cells.clearance(owners, px, py, cap)
    cells.compiled = False
    reference = cells.clearance(owners, px, py, cap)
    np.testing.assert_array_equal(compiled, reference)
    assert (compiled < cap).mean() > 0.1 and (compiled == cap).any()


def test_compiled_spawn_pairs_are_the_numpy_ones():
    from navbench.envs.config import IndoorNavConfig
    from navbench.envs.scenario import SPAWN_PAIRS, ScenarioSampler

    rng = np.random.default_rng(14)
    n = 400
    config = IndoorNavConfig(n_obstacles=(100, 400))
    cells = ObstacleCells(n, 60.0, 60.0, 3.0, 1.0, reach=12.0)
    sampler = ScenarioSampler(config, cells)
    occupied = rng.random((n, len(sampler.sites))) < rng.uniform(0.2, 1.0, size=(n, 1))
    cells.set_lattice(np.arange(n), occupied, sampler.sites, sampler._lattice_shape)
    robots = np.arange(n)
    uniforms = rng.random((n, 4 * SPAWN_PAIRS))
    uniforms[:20] = rng.random((20, 4 * SPAWN_PAIRS)) * 0.05  # no pair 50 m apart: none found
    fixed = [{}] * n
    cells.compiled = True
    found, starts, goals = sampler._first_valid_pairs(robots, uniforms, fixed)
    cells.compiled = False
    found_np, starts_np, goals_np = sampler._first_valid_pairs(robots, uniforms, fixed)
    np.testing.assert_array_equal(found, found_np)
    assert 0 < found.sum() < n - 20 and not found[:20].any()  # full lattices fail too
    np.testing.assert_array_equal(starts[found], starts_np[found])
    np.testing.assert_array_equal(goals[found], goals_np[found])


@pytest.mark.parametrize("slots", ["lattice", "random"])
def test_compiled_swept_contact_is_the_numpy_contact_bit_for_bit(slots):
    """Steps of every length up to the longest, from points near and touching cylinders, on
    lattice layouts (one cylinder per cell) and random ones (several per cell)."""
    rng = np.random.default_rng(15)
    n = 300
    cells = ObstacleCells(n, 60.0, 60.0, 3.0, 1.0, reach=12.0)
    if slots == "lattice":
        sites = np.stack(np.meshgrid(*[np.arange(20) * 3 + 1.5] * 2, indexing="ij"))
        sites = sites.reshape(2, -1).T
        occupied = rng.random((n, len(sites))) < rng.uniform(0.1, 0.6, size=(n, 1))
        cells.set_lattice(np.arange(n), occupied, sites, cells.lattice_shape(sites))
    else:
        layouts = [rng.uniform(-1.0, 61.0, size=(rng.integers(0, 300), 2)) for _ in range(n)]
        cells.set_obstacles(np.arange(n), layouts)
        assert cells.slots > 1
    points = 6000
    owners = rng.integers(0, n, points)
    px, py = rng.uniform(0.3, 59.7, points), rng.uniform(0.3, 59.7, points)
    psi = rng.uniform(-np.pi, np.pi, points)
    ux, uy = np.cos(psi), np.sin(psi)
    length = rng.uniform(0.0, 0.5, points)
    length[:200] = 0.5  # the longest step
    ux[200:300], uy[200:300] = 1.0, 0.0  # along an axis
    args = (owners, px, py, ux, uy, length, 0.3, 0.5)
    cells.compiled = True
    compiled = cells.swept_contact(*args)
    cells.compiled = False
    reference = cells.swept_contact(*args)
    cells.compiled = True
    np.testing.assert_array_equal(compiled, reference)
    hit = np.isfinite(reference)
    assert 0.02 < hit.mean() < 0.9 and (reference[hit] == 0.0).any()  # contacts, some at once


def test_compiled_lattice_layouts_are_the_numpy_ones():
    """The same occupied sites and the same cells for every count from none to all, ties
    among the keys included."""
    from navbench.envs.config import IndoorNavConfig
    from navbench.envs.scenario import ScenarioSampler

    rng = np.random.default_rng(16)
    n = 300
    config = IndoorNavConfig(n_obstacles=(0, 400))
    sites = 400  # the default arena's lattice: 20 x 20
    counts = rng.integers(0, sites + 1, n)
    counts[:3] = [0, sites, 1]
    sides = {}
    for compiled in (True, False):
        cells = ObstacleCells(n, 60.0, 60.0, 3.0, 1.0, reach=12.0)
        cells.compiled = compiled
        sampler = ScenarioSampler(config, cells)
        assert len(sampler.sites) == sites
        keys = np.random.default_rng(17).random((n, sites))
        keys[3:10, :50] = 0.5  # ties
        occupied = sampler._load_layouts(np.arange(n), keys, counts, {})
        sides[compiled] = (occupied, cells.table.copy())
    np.testing.assert_array_equal(sides[True][0], sides[False][0])
    np.testing.assert_array_equal(sides[True][1], sides[False][1])
    assert sides[True][0].sum(axis=1)[0] == 0 and sides[True][0][1].all()


def test_a_lone_robots_rays_are_the_all_cells_numbers_too():
    """A single env's few rays took numpy's all-cells path before they ran compiled: the same
    readings within range on lattice layouts."""
    rng = np.random.default_rng(18)
    got = []
    for _ in range(60):
        cells = ObstacleCells(1, 60.0, 60.0, 3.0, 1.0, reach=12.0)
        sites = np.stack(np.meshgrid(*[np.arange(20) * 3 + 1.5] * 2, indexing="ij"))
        sites = sites.reshape(2, -1).T
        occupied = rng.random((1, len(sites))) < rng.uniform(0.4, 0.9)
        cells.set_lattice(np.zeros(1, dtype=np.int64), occupied, sites, cells.lattice_shape(sites))
        ox, oy, dx, dy = _rays(rng, 1, 12)
        robots = np.zeros((1, 1), dtype=np.int64)
        assert ox.size * cells.nx * cells.ny <= geometry_rays.BRUTE_FORCE_TESTS  # all cells
        got.append(_both(cells, robots, ox, oy, dx, dy))
    _agree(*(np.concatenate([pair[side] for pair in got]) for side in (0, 1)))


@pytest.mark.parametrize(
    "keys",
    [
        np.random.default_rng(3).random(400),
        np.full(400, 0.25),  # all tied
        np.random.default_rng(4).uniform(0.5, 0.5 + 1 / 1024, 400),  # all in one bin
        np.concatenate([np.full(7, np.nextafter(1.0, 0.0)), np.zeros(5), [0.5]]),  # the ends
    ],
)
def test_the_kth_smallest_key_is_the_sorted_one(keys):
    from navbench.envs.cell_kernels import _kth_smallest

    ordered = np.sort(keys)
    for k in range(1, keys.size + 1):
        assert _kth_smallest(keys, k) == ordered[k - 1]
