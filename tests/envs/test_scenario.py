"""Scenario draws: determinism, the lattice, start/goal distance and clearance."""

import math

import numpy as np
import pytest

from navbench.envs import IndoorNavConfig, IndoorNavEnv, IndoorNavVectorEnv, lattice_sites


def _scenario(env):
    u = env.unwrapped
    return u.obstacles.copy(), u.start.copy(), u.goal.copy(), u.scenario.heading


def test_lattice_sites_match_the_contract():
    sites = lattice_sites(IndoorNavConfig())
    assert sites.shape == (400, 2)
    np.testing.assert_array_equal(np.unique(sites[:, 0]), 1.5 + 3.0 * np.arange(20))
    assert sites.max() == 58.5


def test_same_seed_same_scenario_different_seeds_different_layouts():
    env = IndoorNavEnv(n_obstacles=150)
    env.reset(seed=11)
    first = _scenario(env)
    env.reset(seed=12)
    other = _scenario(env)
    env.reset(seed=11)
    again = _scenario(env)
    for a, b in zip(first, again, strict=True):
        np.testing.assert_array_equal(a, b)
    assert not np.array_equal(first[0], other[0])


def test_unseeded_resets_continue_the_stream_deterministically():
    env = IndoorNavEnv()
    env.reset(seed=4)
    env.reset()
    a = _scenario(env)
    env.reset(seed=4)
    env.reset()
    b = _scenario(env)
    np.testing.assert_array_equal(a[0], b[0])


@pytest.mark.parametrize("count", [0, 100, 150, 200, 400])
def test_layouts_sit_on_the_lattice_with_the_requested_count(count):
    env = IndoorNavEnv(n_obstacles=count)
    sites = {tuple(s) for s in lattice_sites(env.config)}
    for seed in range(5):
        env.reset(seed=seed)
        centres = env.unwrapped.obstacles
        assert centres.shape == (count, 2)
        assert len({tuple(c) for c in centres}) == count
        assert {tuple(c) for c in centres} <= sites


def test_a_count_range_is_drawn_per_episode():
    env = IndoorNavEnv(n_obstacles=(100, 200))
    counts = set()
    for seed in range(40):
        env.reset(seed=seed)
        counts.add(len(env.unwrapped.obstacles))
    assert min(counts) >= 100 and max(counts) <= 200
    assert len(counts) > 10


def test_start_and_goal_are_far_apart_and_clear():
    vec = IndoorNavVectorEnv(num_envs=300, n_obstacles=200)
    vec.reset(seed=0)
    core = vec.core
    margin = 0.25 + 0.5
    for i in range(vec.num_envs):
        start, goal = core.start[i], core.goal[i]
        assert np.linalg.norm(goal - start) >= 50.0
        for p in (start, goal):
            assert margin <= p[0] <= 60.0 - margin and margin <= p[1] <= 60.0 - margin
            d = np.linalg.norm(core.obstacles[i] - p, axis=1).min()
            assert d >= 1.0 + margin
    assert (core.speed == 0).all()
    assert (core.heading >= -math.pi).all() and (core.heading < math.pi).all()
    assert np.ptp(core.heading) > 5.0  # headings spread over the circle


def test_impossible_distance_is_refused_up_front():
    with pytest.raises(ValueError, match="min_start_goal_distance"):
        IndoorNavConfig(min_start_goal_distance=90.0)


def test_a_big_world_draws_each_robot_s_scenarios_as_a_lone_robot_does():
    """From 1 024 robots the resets' kernels spread over numba's threads: robot k's episodes
    (first and continued) are still the ones a lone env with its seed draws."""
    vec = IndoorNavVectorEnv(num_envs=1024, n_obstacles=150)
    vec.reset(seed=500)
    picked = [3, 517, 1023]
    first = [(vec.core.obstacles[k].copy(), vec.core.start[k].copy()) for k in picked]
    vec.core.reset(np.arange(1024), None, None)  # every robot's next episode, unseeded
    second = [(vec.core.obstacles[k].copy(), vec.core.start[k].copy()) for k in picked]
    for k, a, b in zip(picked, first, second, strict=True):
        env = IndoorNavEnv(n_obstacles=150)
        env.reset(seed=500 + k)
        np.testing.assert_array_equal(env.unwrapped.obstacles, a[0])
        np.testing.assert_array_equal(env.unwrapped.start, a[1])
        env.reset()
        np.testing.assert_array_equal(env.unwrapped.obstacles, b[0])
        np.testing.assert_array_equal(env.unwrapped.start, b[1])


def test_a_robot_reset_twice_in_one_call_of_a_big_world_keeps_one_thread(monkeypatch):
    """The layouts kernel writes each named robot's cells; with a robot named twice its rows
    run in order on one thread (two threads writing one robot's cells would mix layouts)."""
    from navbench.envs import cell_kernels, scenario

    vec = IndoorNavVectorEnv(num_envs=1024, n_obstacles=150)
    vec.reset(seed=1)
    asked = []
    monkeypatch.setattr(scenario.cell_kernels, "use_threads", asked.append)
    vec.core.reset(np.array([5, 5, 9]), None, None)
    twice, asked[:] = asked[:2], []
    vec.core.reset(np.array([5, 9]), None, None)
    assert twice == [1, 1024] and asked[:2] == [1024, 1024]  # the layouts, the spawn search
    cells = vec.core.cells
    inner = cells._cells[5, cells.pad : cells.pad + cells.nx, cells.pad : cells.pad + cells.ny]
    drawn = inner[..., 0, :].reshape(-1, 2)
    placed = drawn[drawn[:, 0] < 1e5]
    np.testing.assert_array_equal(np.sort(placed, axis=0), np.sort(vec.core.obstacles[5], axis=0))
    assert cell_kernels.AVAILABLE
