"""The evaluation metrics, each one :class:`~navbench.evaluation.metric.Metric` declaration, and
the list they are registered in: the outcome metrics below (success, collisions, time-outs,
time, path, SPL, clearance) and the navigation field's (:mod:`navbench.evaluation.field_metrics`).
A new metric is one declaration and one :func:`register_metric` call; ``navbench evaluate``'s
tables, ``episodes.csv``, ``summary.csv``, MLflow (``eval/<condition>/<column>``) and the report
follow.

Units: rates are fractions in [0, 1], times in s, lengths and clearances in m. Intervals are
95 %: Wilson's for rates, Student's t of the mean otherwise (``evaluation.stats``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from navbench.envs.indoor import CLEARANCE_CAP
from navbench.evaluation.field_metrics import FIELD_METRICS
from navbench.evaluation.metric import NAN, Columns, Metric, aggregate
from navbench.evaluation.stats import mean_interval, wilson_interval

if TYPE_CHECKING:
    from navbench.envs.rollout import EpisodeResult
    from navbench.envs.trajectory import Trajectory

__all__ = [
    "METRICS",
    "Metric",
    "aggregate",
    "episode_values",
    "logged_columns",
    "metric_of_column",
    "register_metric",
    "summarize",
    "unregister_metric",
]


def _rate(count: int, n: int) -> float:
    return count / n if n else NAN


def _success(results: Sequence[EpisodeResult]) -> Columns:
    wins = sum(r.success for r in results)
    low, high = wilson_interval(wins, len(results))
    return {"success_rate": _rate(wins, len(results)), "success_low": low, "success_high": high}


def _not_below_zero(bound: float) -> float:
    """A t interval's lower bound of a quantity that cannot be negative, clipped at 0 (NaN
    kept)."""
    return bound if bound != bound else max(bound, 0.0)


def _time(results: Sequence[EpisodeResult]) -> Columns:
    mean, low, high = mean_interval([r.time_s for r in results if r.success])
    return {"mean_time_s": mean, "time_low_s": _not_below_zero(low), "time_high_s": high}


def _path(results: Sequence[EpisodeResult]) -> Columns:
    wins = [r.path_length_m for r in results if r.success]
    return {"mean_path_length_m": float(np.mean(wins)) if wins else NAN}


def _min_clearance(results: Sequence[EpisodeResult]) -> Columns:
    values = [r.min_clearance_m for r in results]
    return {"min_clearance_m": float(np.min(values)) if values else NAN}


def _mean_min_clearance(results: Sequence[EpisodeResult]) -> Columns:
    values = [r.min_clearance_m for r in results]
    columns = aggregate("mean_min_clearance_m", values, "t")
    columns["mean_min_clearance_m_low"] = _not_below_zero(columns["mean_min_clearance_m_low"])
    kept = [v for v in values if v == v]
    if kept:  # capped (at CLEARANCE_CAP, or a larger proximity distance): no mean lies past it
        cap = max(CLEARANCE_CAP, max(kept))
        high = columns["mean_min_clearance_m_high"]
        columns["mean_min_clearance_m_high"] = min(high, cap) if high == high else high
    return columns


def _spl(results: Sequence[EpisodeResult]) -> Columns:
    """SPL over the solvable episodes whose plan has a length (a start already at the goal
    has no path to weigh: left out, as the field metrics leave it out), and the fraction of
    the planned episodes that are solvable."""
    planned = [r for r in results if not math.isnan(r.shortest_path_m)]
    solvable = [r for r in planned if math.isfinite(r.shortest_path_m)]
    scores = [
        (r.shortest_path_m / max(r.path_length_m, r.shortest_path_m)) if r.success else 0.0
        for r in solvable
        if r.shortest_path_m > 0
    ]
    return {
        "spl": float(np.mean(scores)) if scores else NAN,
        "solvable_rate": _rate(len(solvable), len(planned)) if planned else NAN,
    }


def _pct_ci(row: dict[str, Any]) -> str:
    rate, low, high = (100 * row[k] for k in ("success_rate", "success_low", "success_high"))
    return f"{rate:.1f} ({low:.1f}-{high:.1f})"


def _time_ci(row: dict[str, Any]) -> str:
    """The mean time only: its interval is in the CSV (the table fits 100 columns)."""
    if row["mean_time_s"] != row["mean_time_s"]:  # NaN: no successful episode
        return "-"
    return f"{row['mean_time_s']:.1f}"


def _spl_cell(row: dict[str, Any]) -> str:
    if not row.get("spl_applicable", True):
        return "n/a"  # moving obstacles: the static-map plan does not apply
    spl = row.get("spl", NAN)
    return f"{spl:.3f}" if spl == spl else "-"


def _percent(name: str) -> Callable[[dict[str, Any]], str]:
    return lambda row: f"{100 * row[name]:.1f}"


def _count(name: str) -> Callable[[Sequence[EpisodeResult]], Columns]:
    """The columns of the rate of episodes whose field ``name`` is true: ``<name>_rate`` and
    its Wilson interval, ``<name>_rate_low`` / ``<name>_rate_high``."""

    def columns(results: Sequence[EpisodeResult]) -> Columns:
        hits = sum(bool(getattr(e, name)) for e in results)
        low, high = wilson_interval(hits, len(results))
        rate = f"{name}_rate"
        return {rate: _rate(hits, len(results)), f"{rate}_low": low, f"{rate}_high": high}

    return columns


#: The outcome metrics, in the order of the summary's first columns (navbench 0.2's).
OUTCOME_METRICS: tuple[Metric, ...] = (
    Metric(
        "episodes",
        "episodes evaluated",
        lambda r: {"episodes": len(r)},
        "n",
        lambda w: str(w["episodes"]),
        interval="none",
    ),
    Metric(
        "success_rate",
        "fraction reaching the goal, with its Wilson interval",
        _success,
        "success %",
        _pct_ci,
        interval="wilson",
        scale=100.0,
    ),
    Metric(
        "collision_rate",
        "fraction ending in contact, with its Wilson interval",
        _count("collision"),
        "coll %",
        _percent("collision_rate"),
        interval="wilson",
        scale=100.0,
    ),
    Metric(
        "timeout_rate",
        "fraction reaching the step limit, with its Wilson interval",
        _count("timeout"),
        "t/o %",
        _percent("timeout_rate"),
        interval="wilson",
        scale=100.0,
    ),
    Metric(
        "mean_time_s",
        "completion time of successful episodes (s), with its t interval",
        _time,
        "time s",
        _time_ci,
        unit="s",
    ),
    Metric(
        "mean_path_length_m",
        "path driven in successful episodes (m)",
        _path,
        "path",
        unit="m",
        interval="none",
        table="motion",
        digits=1,
        report="path (m)",
    ),
    Metric(
        "spl",
        "success weighted by the oracle's shortest path (to the goal's centre) over the path"
        " driven, at most 1 a success",
        _spl,
        "SPL",
        _spl_cell,
        interval="none",
    ),
    Metric(
        "min_clearance_m",
        "smallest clearance to any surface over all the episodes (m; 0 once one collided;"
        " measured up to 1 m, or reward.proximity_distance where larger: a clearance past it"
        " reads that)",
        _min_clearance,
        unit="m",
        interval="none",
        report="min clearance (m)",
    ),
    Metric(
        "mean_min_clearance_m",
        "an episode's smallest clearance (m, measured up to 1 m or a larger"
        " reward.proximity_distance), averaged over the episodes",
        _mean_min_clearance,
        "clear m",
        unit="m",
        report="mean min clearance (m)",
    ),
)

#: Every registered metric, in the order of the summary's columns (:func:`register_metric`
#: adds one).
METRICS: tuple[Metric, ...] = (*OUTCOME_METRICS, *FIELD_METRICS)


def register_metric(metric: Metric) -> Metric:
    """Add ``metric`` after the metrics registered so far; returns it. A name already
    registered is refused with ``ValueError``."""
    global METRICS
    if not metric.name.replace("_", "").isalnum():
        raise ValueError(f"metric name: letters, digits and _ only, got {metric.name!r}")
    if metric_of_column(metric.name) is not None:
        raise ValueError(f"metric {metric.name!r} is already registered")
    taken = set(logged_columns()) & set(metric.columns([]))
    if taken:
        raise ValueError(f"metric {metric.name!r}: column {sorted(taken)[0]!r} is another's")
    METRICS = (*METRICS, metric)
    return metric


def unregister_metric(name: str) -> None:
    """Remove the metric ``name``; ``KeyError`` if none is registered under it."""
    global METRICS
    if metric_of_column(name) is None:
        raise KeyError(f"no metric {name!r}")
    METRICS = tuple(m for m in METRICS if m.name != name)


def metric_of_column(column: str) -> Metric | None:
    """The metric whose main column is ``column`` (None for a bound or an unknown column)."""
    return next((m for m in METRICS if m.name == column), None)


def summarize(results: Sequence[EpisodeResult]) -> Columns:
    """Every metric's columns for one condition's episodes (see :data:`METRICS`)."""
    columns: Columns = {}
    for metric in METRICS:
        columns.update(metric.columns(results))
    return columns


def logged_columns() -> list[str]:
    """The summary columns that are logged to MLflow: every metric's (NaN values are not)."""
    return [key for metric in METRICS for key in metric.columns([])]


def episode_values(trajectory: Trajectory) -> dict[str, float]:
    """The per-episode value of each metric that declares one (NaN where undefined)."""
    out: dict[str, float] = {}
    for metric in METRICS:
        if metric.episode is not None:
            value = float(metric.episode(trajectory))
            out[metric.name] = value if math.isfinite(value) else NAN
    return out
