"""The second test beside the bootstrap: Welch's t interval and the permutation p-value."""

import numpy as np
import pytest
from scipy import stats

from navbench.reporting.bootstrap import Estimate
from navbench.reporting.seed_tests import (
    agree_about_zero,
    holm_adjusted,
    permutation_p,
    welch_interval,
)


def test_welch_interval_is_the_textbook_one():
    a = np.array([0.90, 0.92, 0.95, 0.88, 0.91])
    b = np.array([0.85, 0.90, 0.80, 0.86, 0.83, 0.90, 0.88, 0.87, 0.84, 0.86])
    va, vb = a.var(ddof=1) / len(a), b.var(ddof=1) / len(b)
    df = (va + vb) ** 2 / (va**2 / (len(a) - 1) + vb**2 / (len(b) - 1))  # Welch-Satterthwaite
    half = stats.t.ppf(0.975, df) * np.sqrt(va + vb)
    diff = a.mean() - b.mean()
    got = welch_interval(a, b)
    assert got.value == pytest.approx(100 * diff)
    assert (got.low, got.high) == (
        pytest.approx(100 * (diff - half)),
        pytest.approx(100 * (diff + half)),
    )


def test_welch_stays_within_what_a_difference_of_rates_can_be():
    """Two seeds a side: [-61.0, 147.6] pp, a success difference past 100 (a walk)."""
    got = welch_interval(np.array([1.0, 0.2]), np.array([0.0, 0.3]))  # t: [-286, 376] pp
    assert got.value == pytest.approx(45.0) and (got.low, got.high) == (-100.0, 100.0)
    drops = welch_interval(np.array([1.0, -0.5]), np.array([-0.9, 0.0]), limit=2.0)
    assert (drops.low, drops.high) == (-200.0, 200.0)  # a drop is a difference: -1 to 1


def test_welch_needs_two_seeds_a_side_and_some_spread():
    assert welch_interval(np.array([0.5]), np.array([0.4, 0.6])) is None
    assert welch_interval(np.array([0.5, 0.5]), np.array([0.5, 0.5])) is None


def test_the_permutation_p_value_is_exact_for_few_seeds():
    # of the 20 ways to split six seeds three and three, only the split itself and its mirror
    # are as far apart as (1, 2, 3) and (4, 5, 6): p = 2 / 20
    assert permutation_p(np.array([1.0, 2, 3]), np.array([4.0, 5, 6]), "k") == pytest.approx(0.1)
    assert permutation_p(np.array([1.0, 2, 3]), np.array([1.0, 2, 3]), "k") == pytest.approx(1.0)
    assert permutation_p(np.array([1.0]), np.array([4.0, 5]), "k") is None


def test_the_smallest_permutation_p_is_that_of_the_most_extreme_split():
    from navbench.reporting.seed_tests import smallest_p

    for n_a, n_b in ((2, 2), (3, 3), (2, 5), (5, 5)):
        apart = permutation_p(np.arange(n_a) + 0.0, np.arange(n_b) + 100.0, "k")
        assert smallest_p(n_a, n_b) == pytest.approx(apart)  # attained by seeds far apart
    assert smallest_p(2, 2) == pytest.approx(1 / 3) and smallest_p(3, 3) == pytest.approx(0.1)
    assert smallest_p(4, 4) < 0.05  # from four seeds a side it can tell a difference


def test_many_seeds_draw_relabellings_from_a_generator_seeded_by_the_key():
    rng = np.random.default_rng(0)
    a, b = rng.normal(0.5, 0.1, 12), rng.normal(0.7, 0.1, 12)  # 2.7 million relabellings
    assert permutation_p(a, b, "x") == permutation_p(a, b, "x")
    assert permutation_p(a, b, "x") < 0.05


def test_the_tests_agree_only_when_all_three_say_the_same_about_zero():
    apart, across = Estimate(-5.0, -9.0, -1.0), Estimate(-5.0, -10.0, 0.5)
    assert agree_about_zero(apart, apart, 0.01) is True
    assert agree_about_zero(across, across, 0.2) is True
    assert agree_about_zero(apart, across, 0.055) is False  # the bootstrap alone tells it from zero
    assert agree_about_zero(apart, apart, 0.06) is False
    assert agree_about_zero(apart, None, None) is None


def test_holm_steps_down_and_leaves_untested_ones_out():
    """Four tests made (the NaN is not one): 4 x 0.005, 3 x 0.01, then 2 x 0.03 = 0.06, which
    the last one (1 x 0.04) may not undercut: adjusted p never falls as raw p rises."""
    got = holm_adjusted(np.array([0.01, 0.04, 0.03, 0.005, np.nan]))
    np.testing.assert_allclose(got, [0.03, 0.06, 0.06, 0.02, np.nan])
    assert holm_adjusted(np.array([0.6, 0.7]))[1] == 1.0  # capped at 1


def test_holm_matches_statsmodels():
    multitest = pytest.importorskip("statsmodels.stats.multitest")
    p = np.random.default_rng(3).uniform(0, 0.2, size=40)
    expected = multitest.multipletests(p, method="holm")[1]
    np.testing.assert_allclose(holm_adjusted(p), expected)
