"""Hand-computed geometry cases, and the grid's culling against brute force."""

import math

import numpy as np
import pytest

from navbench.envs.geometry import (
    ObstacleCells,
    ray_box_exit,
    ray_circle_entry,
)


def test_ray_meets_cylinder_head_on():
    assert ray_circle_entry(0.0, 0.0, 1.0, 0.0, 5.0, 0.0, 1.0) == pytest.approx(4.0)


def test_ray_meets_cylinder_off_centre():
    # b = 5, |oc|^2 - r^2 = 24.36, disc = 0.64 -> t = 5 - 0.8
    assert ray_circle_entry(0.0, 0.0, 1.0, 0.0, 5.0, 0.6, 1.0) == pytest.approx(4.2)


def test_tangent_ray_touches_and_a_slightly_wider_miss_does_not():
    assert ray_circle_entry(0.0, 0.0, 1.0, 0.0, 5.0, 1.0, 1.0) == pytest.approx(5.0)
    assert ray_circle_entry(0.0, 0.0, 1.0, 0.0, 5.0, 1.001, 1.0) == math.inf


def test_cylinder_behind_the_ray_is_not_seen():
    assert ray_circle_entry(0.0, 0.0, 1.0, 0.0, -5.0, 0.0, 1.0) == math.inf


def test_origin_inside_the_circle_gives_zero():
    assert ray_circle_entry(0.0, 0.0, 1.0, 0.0, 0.5, 0.0, 1.0) == 0.0


def test_ray_starting_next_to_a_wall():
    assert ray_box_exit(0.3, 30.0, -1.0, 0.0, 0, 60, 0, 60) == pytest.approx(0.3)
    d = math.sqrt(0.5)
    assert ray_box_exit(0.3, 30.0, -d, d, 0, 60, 0, 60) == pytest.approx(0.3 / d)
    # pointing away from the near wall: the far wall is 59.7 m off
    assert ray_box_exit(0.3, 30.0, 1.0, 0.0, 0, 60, 0, 60) == pytest.approx(59.7)


def test_ray_into_a_corner_takes_the_nearer_wall():
    d = math.sqrt(0.5)
    assert ray_box_exit(59.0, 58.0, d, d, 0, 60, 0, 60) == pytest.approx(1.0 / d)


def _cells(centres, n=1, radius=1.0):
    cells = ObstacleCells(n, 60.0, 60.0, 3.0, radius, reach=12.0)
    cells.set_obstacles(np.arange(n), [np.asarray(c, dtype=float).reshape(-1, 2) for c in centres])
    return cells


def test_swept_disc_collides_with_a_cylinder_between_two_clear_endpoints():
    # Robot (r = 0.25) from (9, 10) to (11, 10); cylinder (r = 1) at (10, 10.9).
    cells = _cells([[[10.0, 10.9]]])
    one = np.array([0])
    for x in (9.0, 11.0):  # both endpoints clear of the cylinder
        assert math.hypot(x - 10.0, 0.9) > 1.25
    t = cells.swept_contact(
        one,
        np.array([9.0]),
        np.array([10.0]),
        np.array([1.0]),
        np.array([0.0]),
        np.array([2.0]),
        0.25,
        2.0,
    )
    expected = 1.0 - math.sqrt(1.0 - (1.81 - 1.25**2))
    assert t[0] == pytest.approx(expected)
    # the contact point is exactly robot_radius + obstacle_radius from the centre
    assert math.hypot(9.0 + t[0] - 10.0, 0.9) == pytest.approx(1.25)


def test_step_through_a_one_metre_gap_does_not_collide():
    # Cylinders at y = 8.5 and 11.5: surfaces 1 m apart; the robot passes at y = 10.
    cells = _cells([[[10.0, 8.5], [10.0, 11.5]]])
    t = cells.swept_contact(
        np.array([0]),
        np.array([9.0]),
        np.array([10.0]),
        np.array([1.0]),
        np.array([0.0]),
        np.array([2.0]),
        0.25,
        2.0,
    )
    assert t[0] == math.inf


def test_cast_rays_matches_brute_force_on_random_layouts():
    rng = np.random.default_rng(3)
    n = 6
    layouts = [rng.uniform(-1.0, 61.0, size=(rng.integers(0, 120), 2)) for _ in range(n)]
    cells = _cells(layouts, n=n)
    ox = rng.uniform(0.5, 59.5, size=(n, 1))
    oy = rng.uniform(0.5, 59.5, size=(n, 1))
    angles = rng.uniform(-math.pi, math.pi, size=(n, 40))
    dx, dy = np.cos(angles), np.sin(angles)
    # what a sensor reads: the nearer of cylinder and wall (parts of cylinders beyond a wall
    # may be skipped by the grid: nothing inside can see them)
    walls = ray_box_exit(ox, oy, dx, dy, 0, 60, 0, 60)
    cast = cells.cast_rays(np.arange(n)[:, None], ox, oy, dx, dy, 10.0)
    got = np.minimum(np.minimum(cast, walls), 10.0)
    for i, centres in enumerate(layouts):
        if len(centres) == 0:
            assert (cast[i] > 10.0).all()
            continue
        brute = ray_circle_entry(
            ox[i, :, None],
            oy[i, :, None],
            dx[i, :, None],
            dy[i, :, None],
            centres[:, 0],
            centres[:, 1],
            1.0,
        ).min(axis=1)
        brute = np.minimum(np.minimum(brute, walls[i]), 10.0)
        inside = ~(brute == 0.0)  # skip rays whose origin lies inside a random cylinder
        np.testing.assert_allclose(got[i][inside], brute[inside], rtol=0, atol=1e-12)


def test_swept_contact_and_clearance_match_brute_force():
    rng = np.random.default_rng(4)
    n = 200
    layouts = [rng.uniform(0.0, 60.0, size=(40, 2)) for _ in range(n)]
    cells = _cells(layouts, n=n)
    px, py = rng.uniform(1, 59, n), rng.uniform(1, 59, n)
    psi = rng.uniform(-math.pi, math.pi, n)
    ux, uy = np.cos(psi), np.sin(psi)
    length = rng.uniform(0, 2.0, n)
    t = cells.swept_contact(np.arange(n), px, py, ux, uy, length, 0.25, 2.0)
    clear = cells.clearance(np.arange(n), px, py, 2.0)
    for i, c in enumerate(layouts):
        entry = ray_circle_entry(px[i], py[i], ux[i], uy[i], c[:, 0], c[:, 1], 1.25).min()
        assert t[i] == (entry if entry <= length[i] else math.inf)
        d = np.hypot(c[:, 0] - px[i], c[:, 1] - py[i]).min() - 1.0
        assert clear[i] == pytest.approx(min(d, 2.0), abs=1e-12)


def test_many_cylinders_in_one_cell_grow_the_slots():
    centres = np.array([[10.0, 10.0], [10.2, 10.1], [10.4, 10.2], [11.0, 11.0]])
    cells = _cells([centres], radius=0.1)
    assert cells.slots >= 4
    got = cells.cast_rays(
        np.array([[0]]),
        np.array([[5.0]]),
        np.array([[10.0]]),
        np.array([[1.0]]),
        np.array([[0.0]]),
        10.0,
    )
    assert got[0, 0] == pytest.approx(4.9)


def test_few_rays_take_the_all_cells_path_with_the_same_results(monkeypatch):
    import navbench.envs.cell_rays as cell_rays

    rng = np.random.default_rng(8)
    layouts = [rng.uniform(0.0, 60.0, size=(150, 2)) for _ in range(3)]
    cells = _cells(layouts, n=3)
    cells.compiled = False  # the numpy paths
    ox, oy = rng.uniform(1, 59, (3, 1)), rng.uniform(1, 59, (3, 1))
    angles = rng.uniform(-math.pi, math.pi, (3, 12))
    args = (np.arange(3)[:, None], ox, oy, np.cos(angles), np.sin(angles), 10.0)
    monkeypatch.setattr(cell_rays, "BRUTE_FORCE_TESTS", 10**9)
    everything = cells.cast_rays(*args)
    monkeypatch.setattr(cell_rays, "BRUTE_FORCE_TESTS", 0)
    traversal = cells.cast_rays(*args)
    np.testing.assert_allclose(
        np.minimum(everything, 10.0), np.minimum(traversal, 10.0), rtol=0, atol=1e-12
    )
    assert (everything < 10.0).sum() > 5
