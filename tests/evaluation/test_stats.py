import math

import pytest

from navbench.evaluation.stats import mean_interval, wilson_interval


def test_wilson_interval_known_values():
    # 8 of 10: the textbook Wilson interval is (0.490, 0.943)
    low, high = wilson_interval(8, 10)
    assert low == pytest.approx(0.4902, abs=1e-4) and high == pytest.approx(0.9433, abs=1e-4)
    # all or nothing stays inside [0, 1] and is not degenerate
    assert wilson_interval(0, 20)[0] == 0.0 and 0.1 < wilson_interval(0, 20)[1] < 0.2
    assert wilson_interval(20, 20)[1] == 1.0 and 0.8 < wilson_interval(20, 20)[0] < 0.9
    assert wilson_interval(0, 0) == (0.0, 1.0)


def test_wilson_interval_is_exactly_zero_and_one_at_the_ends():
    # by hand, 0 of 50 gave a lower bound of 6.9e-18 (rounding), not 0
    assert wilson_interval(0, 50)[0] == 0.0 and wilson_interval(50, 50)[1] == 1.0
    assert wilson_interval(0, 50)[1] == pytest.approx(0.071348, abs=1e-6)


def test_mean_interval_is_students_t():
    mean, low, high = mean_interval([1.0, 2.0, 3.0, 4.0])
    sd = math.sqrt(5 / 3)
    assert mean == 2.5
    # t(0.975, 3) = 3.182446 (tables); the normal quantile 1.96 would be 40 % too narrow
    assert high - mean == pytest.approx(3.182446 * sd / 2, rel=1e-6)
    assert low == pytest.approx(2 * mean - high)
    assert mean_interval([7.0]) == (7.0, 7.0, 7.0)
    assert all(math.isnan(v) for v in mean_interval([]))
