"""How the agents succeed and fail without faults or noise: SPL, collisions and time-outs per
obstacle count (the table the success aim is read against: success is only part of it)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from navbench.evaluation.conditions import place_order
from navbench.evaluation.stats import wilson_interval
from navbench.reporting.tables import (
    BOOTSTRAP,
    Cell,
    ReportRow,
    SeedResult,
    Table,
    results_rng,
)

NAN = float("nan")

#: The statistics of the table: (summary column, column label, scale to the shown unit).
STATISTICS = (
    ("spl", "SPL", 1.0),
    ("collision_rate", "collision %", 100.0),
    ("timeout_rate", "time-out %", 100.0),
)


def failures_table(rows: Sequence[ReportRow], seed: int = 0) -> Table:
    """SPL (0-1) and the collision and time-out rates (%) at each clean obstacle count of
    Table 2 that a row was evaluated at: mean over seeds, 95 % bootstrap across seeds (one
    seed: see :func:`mean_cell`)."""
    counts = sorted({c.place for r in rows for c in r.by_condition() if c.clean}, key=place_order)
    columns = [f"{label} at {n}" for n in counts for _, label, _ in STATISTICS]
    title = "Success weighted by path length (SPL) and failures without faults or noise"
    table = Table("spl_and_failures", title, "SPL / %", columns, {}, with_paper=False)
    for row in rows:
        clean = {c.place: res for c, res in row.by_condition().items() if c.clean}
        table.cells[row.label] = {}
        for n in counts:
            for key, label, scale in STATISTICS:
                results = clean.get(n)
                cell = mean_cell(results, key, scale, seed) if results else None
                table.cells[row.label][f"{label} at {n}"] = cell
    return table


def mean_cell(results: Sequence[SeedResult], key: str, scale: float, seed: int) -> Cell | None:
    """The mean of statistic ``key`` over the seeds that have it, times ``scale``, with a 95 %
    bootstrap across seeds; for one seed (a baseline), the interval its metric declares
    (:attr:`~navbench.evaluation.metric.Metric.interval`): Wilson's over its episodes for a
    rate, the seed's own logged bounds for a mean, none (NaN bounds) otherwise, as for SPL.
    None if no seed has it."""
    have = [r for r in results if key in r.stats and r.stats[key] == r.stats[key]]
    if not have:
        return None
    values = scale * np.array([r.stats[key] for r in have])
    episodes = int(sum(r.stats.get("episodes", 0) for r in have))
    if len(values) == 1:
        low, high = (scale * b for b in _one_seed_interval(have[0].stats, key, episodes))
    else:
        rng = results_rng(have, seed)
        picks = rng.integers(0, len(values), size=(BOOTSTRAP, len(values)))
        counts = np.array([int(r.stats.get("episodes", 0)) for r in have])
        if _is_rate(key) and counts.min() > 0:  # as the success rate's: seeds, then episodes
            rates = np.clip(values / scale, 0.0, 1.0)
            drawn = scale * rng.binomial(counts[picks], rates[picks]) / counts[picks]
        else:  # a mean without its episodes here: across seeds only
            drawn = values[picks]
        low, high = (float(q) for q in np.quantile(drawn.mean(axis=1), [0.025, 0.975]))
        if low == high:  # every seed alike: the bootstrap across seeds is a point
            low, high = (scale * b for b in _pooled_interval(have, key, episodes))
    return Cell(float(values.mean()), low, high, len(have), episodes)


def _is_rate(key: str) -> bool:
    """Whether statistic ``key`` is a rate over episodes (its metric's interval is Wilson's)."""
    from navbench.evaluation.metrics import metric_of_column

    metric = metric_of_column(key)
    return metric is not None and metric.interval == "wilson"


def _pooled_interval(results: Sequence[SeedResult], key: str, episodes: int) -> tuple[float, float]:
    """Where seeds agree exactly: a rate's Wilson interval over all their episodes pooled; no
    interval (NaN bounds) for any other statistic, never a zero-width one."""
    if not _is_rate(key) or not episodes:
        return NAN, NAN
    count = round(sum(float(r.stats[key]) * r.stats.get("episodes", 0) for r in results))
    return wilson_interval(count, episodes)


def _one_seed_interval(stats: dict[str, float], key: str, episodes: int) -> tuple[float, float]:
    """The 95 % interval of one seed's statistic ``key``, as its metric declares it."""
    from navbench.evaluation.metrics import metric_of_column

    metric = metric_of_column(key)
    kind = metric.interval if metric is not None else "none"
    if kind == "wilson" and episodes:
        return wilson_interval(round(float(stats[key]) * episodes), episodes)
    bounds = (stats.get(f"{key}_low", NAN), stats.get(f"{key}_high", NAN))
    return bounds if kind == "t" and bounds[0] < bounds[1] else (NAN, NAN)
