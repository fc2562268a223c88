"""A second test beside the bootstrap, over seeds alone: Welch's t interval and a
permutation p-value for the difference of two rows' mean per-seed scores.

The bootstrap (:mod:`navbench.reporting.bootstrap`) resamples seeds and scenarios; these treat
each seed's score (its success rate, mean over a scope's tasks) as one observation and ask
only how far the seeds of A and B are apart. With ten or five seeds a side they are the more
cautious reading: a comparison whose bootstrap interval excludes zero while Welch's interval
or the permutation test does not is marked, and the published wording follows the cautious one.
"""

from __future__ import annotations

import math
import warnings
import zlib

import numpy as np
from scipy import stats

from navbench.reporting.bootstrap import Estimate

#: Random relabellings of the permutation test when the exact set is larger.
PERMUTATIONS = 20_000
#: The level below which a permutation p-value calls a difference non-zero.
ALPHA = 0.05


def welch_interval(
    a: np.ndarray, b: np.ndarray, scale: float = 100.0, limit: float = 1.0
) -> Estimate | None:
    """Mean of ``a`` minus mean of ``b`` (per-seed scores, 0-1) times ``scale``, with its
    95 % Welch t interval (unequal variances) clipped to what such a difference can be,
    ``[-limit, limit]`` (1 for success rates: a t interval of few seeds runs past 100 pp);
    None with fewer than two seeds a side or no spread at all."""
    if len(a) < 2 or len(b) < 2 or np.var(a) + np.var(b) == 0.0:
        return None
    with warnings.catch_warnings():  # seeds all alike: no spread, no interval (None below)
        warnings.simplefilter("ignore", RuntimeWarning)
        low, high = stats.ttest_ind(a, b, equal_var=False).confidence_interval(0.95)
    if not (math.isfinite(low) and math.isfinite(high)):
        return None
    point = float(np.mean(a) - np.mean(b))
    low, high = max(float(low), -limit), min(float(high), limit)
    return Estimate(scale * point, scale * low, scale * high)


def permutation_p(a: np.ndarray, b: np.ndarray, key: str) -> float | None:
    """The two-sided p-value of the difference of means of ``a`` and ``b`` when the seeds'
    labels are exchanged (every relabelling when there are at most :data:`PERMUTATIONS`, else
    that many drawn with a generator seeded by ``key``); None with fewer than two seeds a
    side."""
    if len(a) < 2 or len(b) < 2:
        return None
    result = stats.permutation_test(
        (np.asarray(a, float), np.asarray(b, float)),
        lambda x, y, axis: np.mean(x, axis=axis) - np.mean(y, axis=axis),
        permutation_type="independent",
        vectorized=True,
        n_resamples=PERMUTATIONS,
        alternative="two-sided",
        random_state=np.random.default_rng(zlib.crc32(key.encode())),
    )
    return float(result.pvalue)


def smallest_p(seeds_a: int, seeds_b: int) -> float:
    """The smallest two-sided p-value :func:`permutation_p` can give with ``seeds_a`` and
    ``seeds_b`` seeds: 2 / C(seeds_a + seeds_b, seeds_a), the observed split and its mirror
    the most extreme of all (1/3 with 2 and 2 seeds, 0.1 with 3 and 3; at or above
    :data:`ALPHA` the test can tell no difference from zero)."""
    return min(1.0, 2.0 / math.comb(seeds_a + seeds_b, seeds_a))


def agree_about_zero(bootstrap: Estimate, welch: Estimate | None, p: float | None) -> bool | None:
    """Whether the bootstrap interval, Welch's interval and the permutation test all say the
    same about zero (each: the difference is or is not told apart from zero); None when the
    second test could not be made."""
    if welch is None or p is None:
        return None
    return bootstrap.excludes_zero == welch.excludes_zero == (p < ALPHA)


def holm_adjusted(p_values: np.ndarray) -> np.ndarray:
    """Holm's step-down adjustment of ``p_values`` (one family of tests; NaN for a test not
    made, left out of the family's size): the i-th smallest of m p-values becomes the
    largest of ``min(1, (m - j + 1) p_(j))`` over j <= i. A test is told from zero at level
    alpha, the family's error rate held at alpha, when its adjusted p is below alpha."""
    p = np.asarray(p_values, dtype=float)
    adjusted = np.full(p.shape, np.nan)
    made = np.flatnonzero(~np.isnan(p))
    order = made[np.argsort(p[made], kind="stable")]
    scaled = (len(order) - np.arange(len(order))) * p[order]
    adjusted[order] = np.minimum(1.0, np.maximum.accumulate(scaled))
    return adjusted
