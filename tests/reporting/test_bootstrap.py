import numpy as np

from navbench.reporting.bootstrap import drawn_rates, scenario_weights, seed_draws


def test_scenario_weights_count_each_scenarios_draws_in_each_replicate():
    weights = scenario_weights(7, 50, np.random.default_rng(3))
    draws = np.random.default_rng(3).integers(0, 7, size=(50, 7))  # the same draws
    assert weights.dtype == np.float64 and weights.shape == (50, 7)
    assert np.array_equal(weights, [np.bincount(row, minlength=7) for row in draws])
    assert (weights.sum(axis=1) == 7).all()


def test_drawn_rates_score_the_drawn_seeds_on_the_drawn_scenarios():
    success = np.array([[1.0, 0.0, 1.0, 1.0], [0.0, 0.0, 1.0, 0.0]])  # 2 seeds x 4 scenarios
    weights = np.array([[1.0, 1.0, 1.0, 1.0], [0.0, 4.0, 0.0, 0.0]])  # all once; #1 four times
    picks = np.array([[0, 1], [1, 1]])
    rates = drawn_rates(success, weights, picks)
    assert np.array_equal(rates, [[0.75, 0.25], [0.0, 0.0]])
    assert seed_draws(3, 10, np.random.default_rng(0)).max() < 3
