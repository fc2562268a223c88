"""A metric, declared once: :class:`Metric` says what it records per episode, how it aggregates
over a condition's episodes, its unit, its interval and its titles;
:func:`navbench.evaluation.metrics.register_metric` adds it, and every output follows from the
declaration: ``navbench evaluate``'s tables,
``episodes.csv`` (the per-episode value), ``summary.csv`` and MLflow
(``eval/<condition>/<name>``, with its bounds ``<name>_low`` / ``<name>_high``; the success
rate's and the completion time's keep navbench 0.2's names, ``success_low`` / ``success_high``
and ``time_low_s`` / ``time_high_s``), and the report's tables.

A metric with a per-episode value (``episode``) needs nothing else::

    register_metric(Metric(
        "mean_speed_mps", "mean speed over the episode (m/s)", unit="m/s",
        episode=lambda t: float(t.speed[1:].mean()), title="v m/s", report="speed (m/s)"))

The built-in ones are declared in :mod:`navbench.evaluation.metrics` (success, collisions,
time-outs, time, path, SPL, clearance) and :mod:`navbench.evaluation.field_metrics` (path
efficiency, SoftSPL, smoothness, pedestrians, decision time, BARN's score).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import KW_ONLY, dataclass
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from navbench.evaluation.stats import mean_interval, wilson_interval

if TYPE_CHECKING:
    from navbench.envs.rollout import EpisodeResult
    from navbench.envs.trajectory import Trajectory

NAN = float("nan")
Columns = dict[str, float]
#: How a metric's interval is made: ``wilson`` for a rate (per-episode values 0 or 1), ``t``
#: for a mean (Student's t over the episodes that define it), ``none``.
IntervalKind = Literal["wilson", "t", "none"]


@dataclass(frozen=True)
class Metric:
    """One metric of a condition.

    Attributes:
        name: its main summary column and MLflow statistic; with ``episode``, also its
            ``episodes.csv`` column.
        meaning: what it is, with its unit (``navbench list metrics``, the docs).
        unit: the unit of its value as stored ("" for a ratio or a count; rates are fractions).
        episode: a :class:`~navbench.envs.trajectory.Trajectory` -> the episode's value
            (NaN where it is undefined: such episodes are left out of the mean). The summary
            columns are then the mean over the episodes and, for ``interval`` ``t`` or
            ``wilson``, ``<name>_low`` and ``<name>_high``.
        interval: how its 95 % interval is made (:data:`IntervalKind`).
        title: its column in ``navbench evaluate``'s tables ("" = not shown).
        table: which of ``evaluate``'s tables shows it: ``outcome``, ``motion`` or
            ``pedestrians`` (a table shown only where a metric in it is defined).
        report: its column title in the report's navigation-metrics tables ("" = not there).
        scale: what its value is multiplied by when shown (100 for a rate shown in %).
        digits: decimals shown.
        limits: the range its values can take, if bounded (a t interval is clipped to it).
        compute: for a metric made from the episodes' fixed fields instead of ``episode``:
            episodes -> its columns (the main one first). ``name``, ``meaning``, ``compute``,
            ``title`` and ``show`` may be given by position (navbench 0.2's order); the rest
            by keyword.
        show: a summary row -> its cell in ``evaluate``'s table (default: the scaled value).
    """

    name: str
    meaning: str
    compute: Callable[[Sequence[EpisodeResult]], Columns] | None = None
    title: str = ""
    show: Callable[[dict[str, Any]], str] | None = None
    _: KW_ONLY
    unit: str = ""
    episode: Callable[[Trajectory], float] | None = None
    interval: IntervalKind = "t"
    table: Literal["outcome", "motion", "pedestrians"] = "outcome"
    report: str = ""
    scale: float = 1.0
    digits: int = 2
    limits: tuple[float, float] | None = None

    def columns(self, results: Sequence[EpisodeResult]) -> Columns:
        """This metric's summary columns for one condition's episodes."""
        if self.compute is not None:
            return self.compute(results)
        values = [r.values.get(self.name, NAN) for r in results]
        columns = aggregate(self.name, values, self.interval)
        if self.limits is not None and f"{self.name}_low" in columns:
            for bound in (f"{self.name}_low", f"{self.name}_high"):
                columns[bound] = float(np.clip(columns[bound], *self.limits))
        return columns

    def cell(self, row: dict[str, Any]) -> str:
        """Its cell in ``navbench evaluate``'s table ("-" where undefined)."""
        if self.show is not None:
            return self.show(row)
        value = row.get(self.name, NAN)
        return "-" if value != value else f"{self.scale * value:.{self.digits}f}"


def aggregate(name: str, values: Sequence[float], interval: IntervalKind) -> Columns:
    """``{name: mean, name_low, name_high}`` of the defined (non-NaN) ``values`` with an
    ``interval`` 95 % interval (no bounds for ``none``); NaN where none is defined."""
    kept = [float(v) for v in values if v == v]
    mean = float(np.mean(kept)) if kept else NAN
    if interval == "none":
        return {name: mean}
    if interval == "wilson":
        low, high = wilson_interval(round(sum(kept)), len(kept)) if kept else (NAN, NAN)
    else:
        _, low, high = mean_interval(kept)
    return {name: mean, f"{name}_low": low, f"{name}_high": high}
