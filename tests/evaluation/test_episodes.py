"""Evaluation on explicitly seeded scenarios."""

import numpy as np

from navbench.agents.baselines.reactive import ReactiveController
from navbench.envs import IndoorNavConfig
from navbench.evaluation.episodes import evaluation_seeds, run_episodes, success_rate


def test_each_seed_plays_exactly_its_own_scenario_and_results_are_paired():
    params = {"n_obstacles": 120}
    controller = ReactiveController(IndoorNavConfig(**params))
    seeds = evaluation_seeds(40)
    a = run_episodes(controller, seeds, params)
    b = run_episodes(controller, list(reversed(seeds)), params)
    assert [r.seed for r in a] == seeds
    assert a == list(reversed(b))  # same seed, same episode, wherever it sits in the batch
    for r in a:
        assert r.success + r.collision + r.timeout == 1
        assert r.start_goal_distance_m >= 50.0
        if r.success:
            # at least the straight line, minus the goal tolerance at both ends of the count
            assert r.path_length_m >= r.start_goal_distance_m - 1.0 - 2.0
            assert r.time_s == r.steps * 1.0
        assert r.min_clearance_m >= 0.0
    assert 0.3 < success_rate(a) < 1.0


def test_a_robot_that_never_moves_times_out():
    params = {"n_obstacles": 50, "max_steps": 12}
    still = lambda obs: np.tile([-1.0, 0.0], (len(obs), 1))  # noqa: E731
    results = run_episodes(still, evaluation_seeds(5), params)
    assert all(r.timeout and r.steps == 12 and r.path_length_m == 0.0 for r in results)
