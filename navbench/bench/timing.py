"""Timing helpers of the benchmarks: medians of repeated, timed runs."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable


def median_rate(run: Callable[[], int], repeats: int) -> float:
    """Median of ``work / seconds`` over ``repeats`` timed calls of ``run`` (after one untimed
    warm-up call); ``run`` returns the work it did (steps, robot-steps...)."""
    run()
    rates = []
    for _ in range(repeats):
        start = time.perf_counter()
        work = run()
        rates.append(work / (time.perf_counter() - start))
    return statistics.median(rates)
