"""Rays, swept discs and clearances against an occupancy grid's blocked cells: exact against a
brute-force reference on random poses, and on hand-made cases (a corridor, a door, a corner)."""

import math

import numpy as np
import pytest

from navbench.envs.mapworld.grid_geometry import GridObstacles


def _reference_ray(grid, ox, oy, dx, dy, max_range):
    """Brute force: the smallest t >= 0 at which the ray is in or on a blocked square (or has
    left the grid), at most max_range; every square tested by the slab method."""
    res, (gx, gy) = grid.resolution, grid.origin
    boxes = [
        (gx + c * res, gy + r * res, gx + (c + 1) * res, gy + (r + 1) * res)
        for r, c in zip(*np.nonzero(grid.padded[1:-1, 1:-1]), strict=True)
    ]
    best = max_range
    for x0, y0, x1, y1 in boxes:
        lo, hi = 0.0, math.inf
        for o, d, a, b in ((ox, dx, x0, x1), (oy, dy, y0, y1)):
            if d == 0:
                if not a <= o <= b:
                    lo, hi = math.inf, -math.inf
            else:
                t0, t1 = sorted(((a - o) / d, (b - o) / d))
                lo, hi = max(lo, t0), min(hi, t1)
        if lo <= hi:
            best = min(best, lo)
    # leaving the grid: outside is blocked
    w, h = grid.cols * res, grid.rows * res
    exits = []
    for o, d, a, b in ((ox, dx, gx, gx + w), (oy, dy, gy, gy + h)):
        if d > 0:
            exits.append((b - o) / d)
        elif d < 0:
            exits.append((a - o) / d)
    return min(best, *exits)


def _reference_distance(grid, x, y):
    """Brute force: the distance from (x, y) to the nearest blocked square or the outside."""
    res, (gx, gy) = grid.resolution, grid.origin
    w, h = grid.cols * res, grid.rows * res
    best = max(0.0, min(x - gx, gx + w - x, y - gy, gy + h - y))
    for r, c in zip(*np.nonzero(grid.padded[1:-1, 1:-1]), strict=True):
        ex = max(gx + c * res - x, x - gx - (c + 1) * res, 0.0)
        ey = max(gy + r * res - y, y - gy - (r + 1) * res, 0.0)
        best = min(best, math.hypot(ex, ey))
    return best


def _random_grid(seed, rows=14, cols=18, fill=0.2, res=0.1):
    rng = np.random.default_rng(seed)
    return GridObstacles(rng.random((rows, cols)) < fill, res, (-0.3, 0.7)), rng


@pytest.mark.parametrize("seed", range(3))
def test_rays_are_exact_against_brute_force_on_random_poses(seed):
    grid, rng = _random_grid(seed)
    n = 300
    px = rng.uniform(-0.3, -0.3 + 1.8, n)
    py = rng.uniform(0.7, 0.7 + 1.4, n)
    angle = rng.uniform(-math.pi, math.pi, n)
    angle[:40] = rng.choice([0, math.pi / 2, math.pi, -math.pi / 2, math.pi / 4], 40)  # axis rays
    dx, dy = np.cos(angle), np.sin(angle)
    dx[:40][np.abs(dx[:40]) < 1e-12] = 0.0
    dy[:40][np.abs(dy[:40]) < 1e-12] = 0.0
    got = grid.cast_rays(px, py, dx, dy, 1.0)
    want = [_reference_ray(grid, *a, 1.0) for a in zip(px, py, dx, dy, strict=True)]
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)


def test_a_corridor_a_door_and_a_corner():
    # corridor: walls in rows 0 and 4 of 0.1 m cells, free rows 1-3 (y 0.1-0.4)
    corridor = np.zeros((5, 20), dtype=bool)
    corridor[[0, 4]] = True
    grid = GridObstacles(corridor, 0.1, (0.0, 0.0))
    up = grid.cast_rays(np.array([1.0]), np.array([0.25]), np.array([0.0]), np.array([1.0]), 5.0)
    along = grid.cast_rays(np.array([0.5]), np.array([0.25]), np.array([1.0]), np.array([0.0]), 5.0)
    assert up == pytest.approx([0.15]) and along == pytest.approx([1.5])  # the grid ends at 2 m
    contact = grid.swept_contact(np.array([1.0]), np.array([0.25]), np.array([0.0]),
                                 np.array([1.0]), np.array([0.1]), 0.1, 0.1)  # fmt: skip
    assert contact == pytest.approx([0.05])  # the disc's top reaches y = 0.4
    # door: a wall at column 10 with a gap of one cell (y 0.2-0.3)
    wall = np.zeros((5, 20), dtype=bool)
    wall[:, 10] = True
    wall[2, 10] = False
    door = GridObstacles(wall, 0.1, (0.0, 0.0))

    def through(radius):
        return door.swept_contact(np.array([0.8]), np.array([0.25]), np.array([1.0]),
                                  np.array([0.0]), np.array([0.4]), radius, 0.4)[0]  # fmt: skip

    assert through(0.049) == math.inf  # a disc narrower than the door passes
    assert through(0.05) == pytest.approx(0.2)  # exactly as wide: it touches both jambs at x = 1
    assert through(0.06) < 0.2  # wider: it touches a jamb's corner before the wall's face
    # corner: a ray at 45 degrees grazes the corner of a cell touching it diagonally
    cells = np.zeros((4, 4), dtype=bool)
    cells[2, 1] = True  # x 1-2, y 2-3 at 1 m cells: its lower-right corner is (2, 2)
    corner = GridObstacles(cells, 1.0, (0.0, 0.0))
    d = math.sqrt(0.5)
    graze = corner.cast_rays(np.array([0.5]), np.array([0.5]), np.array([d]), np.array([d]), 9.0)
    assert graze == pytest.approx([1.5 * math.sqrt(2)])
    cells[2, 1], cells[2, 2] = False, True  # only the diagonal cell beyond the corner (2, 2)
    diagonal = GridObstacles(cells, 1.0, (0.0, 0.0))
    through = diagonal.cast_rays(
        np.array([0.5]), np.array([0.5]), np.array([d]), np.array([d]), 9.0
    )
    assert through == pytest.approx([1.5 * math.sqrt(2)])


def test_a_disc_touching_a_cell_edge_on_its_far_side_is_in_contact():
    # a wall at x 2-3 (1 m cells), a disc of radius 0.5 at x = 3.5 moving away from it
    cells = np.zeros((3, 6), dtype=bool)
    cells[:, 2] = True
    grid = GridObstacles(cells, 1.0, (0.0, 0.0))
    away = grid.swept_contact(np.array([3.5]), np.array([1.5]), np.array([1.0]), np.array([0.0]),
                              np.array([0.5]), 0.5, 0.5)  # fmt: skip
    assert away.tolist() == [0.0]
    assert grid.clearance(np.array([3.5]), np.array([1.5]), 2.0).tolist() == [0.5]
    on_edge = grid.cast_rays(np.array([3.0]), np.array([1.5]), np.array([1.0]), np.array([0.0]), 5)
    assert on_edge.tolist() == [0.0]  # a ray from the wall's face, away from it, touches it


@pytest.mark.parametrize("seed", range(3))
def test_a_swept_disc_touches_exactly_where_its_distance_is_its_radius(seed):
    grid, rng = _random_grid(seed + 10, fill=0.1)
    n, radius, step = 120, 0.12, 0.3
    px, py = rng.uniform(-0.3, 1.5, n), rng.uniform(0.7, 2.1, n)
    angle = rng.uniform(-math.pi, math.pi, n)
    ux, uy = np.cos(angle), np.sin(angle)
    length = rng.uniform(0.0, step, n)
    t = grid.swept_contact(px, py, ux, uy, length, radius, step)
    for i in range(n):
        start = _reference_distance(grid, px[i], py[i])
        if start <= radius:
            assert t[i] == 0.0
            continue
        end = length[i] if t[i] == math.inf else t[i]
        samples = np.linspace(0.0, end, 60)[:-1] if t[i] != math.inf else np.linspace(0, end, 60)
        clear = [_reference_distance(grid, px[i] + s * ux[i], py[i] + s * uy[i]) for s in samples]
        assert min(clear) >= radius - 1e-9  # no contact before
        if t[i] != math.inf:
            touching = _reference_distance(grid, px[i] + t[i] * ux[i], py[i] + t[i] * uy[i])
            assert touching == pytest.approx(radius, abs=1e-9)  # contact at t


def test_clearance_is_the_distance_to_the_nearest_blocked_square():
    grid, rng = _random_grid(7, fill=0.08)
    px, py = rng.uniform(-0.3, 1.5, 200), rng.uniform(0.7, 2.1, 200)
    got = grid.clearance(px, py, 0.5)
    want = [min(_reference_distance(grid, x, y), 0.5) for x, y in zip(px, py, strict=True)]
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
