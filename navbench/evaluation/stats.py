"""Confidence intervals used by evaluation and the report."""

from __future__ import annotations

import math
from collections.abc import Sequence

#: two-sided 95 % normal quantile (kept for navbench 0.2's users; the intervals use scipy)
Z95 = 1.959963984540054


def wilson_interval(successes: int, trials: int) -> tuple[float, float]:
    """The 95 % Wilson score interval (fractions in [0, 1]) of ``successes`` out of ``trials``
    (scipy's ``binomtest(...).proportion_ci(method="wilson")``: exactly 0 at no successes, 1
    at all); ``(0, 1)`` when there are no trials."""
    from scipy.stats import binomtest

    if trials <= 0:
        return 0.0, 1.0
    ci = binomtest(int(successes), int(trials)).proportion_ci(0.95, method="wilson")
    return float(ci.low), float(ci.high)


def mean_interval(values: Sequence[float]) -> tuple[float, float, float]:
    """``(mean, low, high)``: the mean with its 95 % Student's t interval
    (``mean -/+ t(0.975, n - 1) * sd / sqrt(n)``, sample sd); NaNs when empty, the mean three
    times for one value (no spread to estimate)."""
    from scipy.stats import t

    n = len(values)
    if n == 0:
        return math.nan, math.nan, math.nan
    mean = sum(values) / n
    if n == 1:
        return mean, mean, mean
    var = sum((v - mean) ** 2 for v in values) / (n - 1)
    half = float(t.ppf(0.975, n - 1)) * math.sqrt(var / n)
    return mean, mean - half, mean + half
