"""The oracle: shortest paths on known maps, its controller, and SPL."""

import math

import numpy as np
import pytest

from navbench.agents.baselines.oracle import OracleController, plan_path
from navbench.envs import IndoorNavConfig
from navbench.evaluation.episodes import EpisodeResult, evaluation_seeds, run_episodes
from navbench.evaluation.metrics import summarize

CONFIG = IndoorNavConfig()


def test_empty_room_gives_the_straight_line():
    plan = plan_path(np.zeros((0, 2)), np.array([5.0, 5.0]), np.array([50.0, 40.0]), CONFIG)
    assert plan.solvable
    assert plan.length_m == pytest.approx(math.hypot(45.0, 35.0), abs=1e-9)
    assert len(plan.waypoints) == 2


def test_detour_around_one_cylinder_matches_the_tangent_path():
    # centre 25 m from start and goal; the robot's centre must stay 1.25 m from it
    plan = plan_path(np.array([[30.0, 5.0]]), np.array([5.0, 5.0]), np.array([55.0, 5.0]), CONFIG)
    r, d = 1.25, 25.0
    exact = 2 * math.sqrt(d * d - r * r) + r * (math.pi - 2 * math.acos(r / d))
    assert exact > 50.0
    assert plan.length_m == pytest.approx(exact, abs=0.05)
    assert plan.length_m >= exact - 1e-6  # a grid path is never shorter than the true one


def test_the_one_metre_gap_between_lattice_neighbours_is_passable():
    # a full column of cylinders at x = 31.5 (pitch 3): only the 1 m gaps let the robot through
    wall = np.array([[31.5, 1.5 + 3.0 * k] for k in range(20)])
    plan = plan_path(wall, np.array([20.0, 30.0]), np.array([45.0, 30.0]), CONFIG)
    assert plan.solvable and plan.length_m < 26.0


def test_a_closed_wall_is_unsolvable_and_the_oracle_waits():
    wall = np.array([[30.0, 0.5 + 1.5 * k] for k in range(41)])  # overlapping cylinders
    plan = plan_path(wall, np.array([10.0, 30.0]), np.array([50.0, 30.0]), CONFIG)
    assert not plan.solvable and plan.length_m == math.inf
    params = {"max_steps": 20}
    controller = OracleController(IndoorNavConfig(**params))
    from navbench.envs import IndoorNavVectorEnv

    env = IndoorNavVectorEnv(num_envs=1, autoreset_mode="Disabled", **params)
    obs, _ = env.reset(
        seed=0,
        options={"obstacles": wall, "start": [10.0, 30.0], "goal": [50.0, 30.0], "heading": 0.0},
    )
    controller.begin(env.core)
    for _ in range(5):
        obs, *_ = env.step(controller(obs))
    np.testing.assert_allclose(env.core.position[0], [10.0, 30.0])


def test_the_oracle_reaches_almost_every_goal_without_touching_anything():
    params = {"n_obstacles": 150}
    results = run_episodes(
        OracleController(IndoorNavConfig(**params)), evaluation_seeds(40), params
    )
    assert sum(r.success for r in results) >= 38  # measured 99 % on 100 episodes
    assert sum(r.collision for r in results) <= 1


def _result(success, path, shortest):
    return EpisodeResult(0, success, not success, False, 10, 10.0, path, 50.0, 0.5, 0.0, shortest)


def test_spl_weights_success_by_the_shortest_path():
    results = [
        _result(True, 60.0, 60.0),
        _result(True, 80.0, 60.0),
        _result(False, 20.0, 60.0),
        _result(False, 5.0, math.inf),
    ]
    stats = summarize(results)
    assert stats["spl"] == pytest.approx((1.0 + 60.0 / 80.0 + 0.0) / 3)
    assert stats["solvable_rate"] == pytest.approx(0.75)
    assert math.isnan(summarize([_result(True, 1.0, math.nan)])["spl"])
