"""Evaluation metrics, each declared once: how it is computed from a condition's episodes,
the summary columns (which are also its MLflow statistics, ``eval/<condition>/<column>``), and
how ``navbench evaluate`` displays it. Adding a metric is one :class:`Metric` in
:data:`METRICS`; the summary CSV, the MLflow logging and the table follow.

Units: rates are fractions in [0, 1], times in s, lengths and clearances in m. Intervals are
95 %: Wilson's for rates, the t interval of the mean for times (``evaluation.stats``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from navbench.evaluation.episodes import EpisodeResult
from navbench.evaluation.stats import mean_interval, wilson_interval

NAN = float("nan")
Columns = dict[str, float]


@dataclass(frozen=True)
class Metric:
    """One metric of a condition.

    Attributes:
        name: its main column (a summary column and MLflow statistic).
        meaning: what it is, with its unit.
        compute: episodes -> its columns (the main one first; bounds ``<...>_low/high``).
        title: its column in ``navbench evaluate``'s table ("" = not shown).
        show: a summary row -> that cell's text.
    """

    name: str
    meaning: str
    compute: Callable[[Sequence[EpisodeResult]], Columns]
    title: str = ""
    show: Callable[[dict[str, Any]], str] | None = None


def _rate(count: int, n: int) -> float:
    return count / n if n else NAN


def _success(results: Sequence[EpisodeResult]) -> Columns:
    wins = sum(r.success for r in results)
    low, high = wilson_interval(wins, len(results))
    return {"success_rate": _rate(wins, len(results)), "success_low": low, "success_high": high}


def _time(results: Sequence[EpisodeResult]) -> Columns:
    mean, low, high = mean_interval([r.time_s for r in results if r.success])
    return {"mean_time_s": mean, "time_low_s": low, "time_high_s": high}


def _path(results: Sequence[EpisodeResult]) -> Columns:
    wins = [r.path_length_m for r in results if r.success]
    return {"mean_path_length_m": float(np.mean(wins)) if wins else NAN}


def _clearance(results: Sequence[EpisodeResult]) -> Columns:
    values = [r.min_clearance_m for r in results]
    if not values:
        return {"min_clearance_m": NAN, "mean_min_clearance_m": NAN}
    return {
        "min_clearance_m": float(np.min(values)),
        "mean_min_clearance_m": float(np.mean(values)),
    }


def _spl(results: Sequence[EpisodeResult]) -> Columns:
    planned = [r for r in results if not math.isnan(r.shortest_path_m)]
    solvable = [r for r in planned if math.isfinite(r.shortest_path_m)]
    scores = [
        (r.shortest_path_m / max(r.path_length_m, r.shortest_path_m)) if r.success else 0.0
        for r in solvable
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


#: The evaluation metrics, in the order of the summary's columns.
METRICS: tuple[Metric, ...] = (
    Metric(
        "episodes",
        "episodes evaluated",
        lambda r: {"episodes": len(r)},
        "n",
        lambda w: str(w["episodes"]),
    ),
    Metric(
        "success_rate",
        "fraction reaching the goal, with its Wilson interval",
        _success,
        "success %",
        _pct_ci,
    ),
    Metric(
        "collision_rate",
        "fraction ending in contact",
        lambda r: {"collision_rate": _rate(sum(e.collision for e in r), len(r))},
        "coll %",
        _percent("collision_rate"),
    ),
    Metric(
        "timeout_rate",
        "fraction reaching the step limit",
        lambda r: {"timeout_rate": _rate(sum(e.timeout for e in r), len(r))},
        "t/o %",
        _percent("timeout_rate"),
    ),
    Metric(
        "mean_time_s",
        "completion time of successful episodes (s), with its interval",
        _time,
        "time s",
        _time_ci,
    ),
    Metric("mean_path_length_m", "path driven in successful episodes (m)", _path),
    Metric(
        "spl",
        "success weighted by the oracle's shortest path over the path driven",
        _spl,
        "SPL",
        _spl_cell,
    ),
    Metric(
        "min_clearance_m",
        "smallest clearance to any surface over the episodes (m), and its mean per episode",
        _clearance,
        "clear m",
        lambda row: f"{row['min_clearance_m']:.2f}",
    ),
)


def summarize(results: Sequence[EpisodeResult]) -> Columns:
    """Every metric's columns for one condition's episodes (see :data:`METRICS`)."""
    columns: Columns = {}
    for metric in METRICS:
        columns.update(metric.compute(results))
    return columns


def logged_columns() -> list[str]:
    """The summary columns that are logged to MLflow: every metric's (NaN values are not)."""
    return [key for metric in METRICS for key in metric.compute([])]
