"""The metrics the robot-navigation field reports beside success and SPL, each one
:class:`~navbench.evaluation.metric.Metric` with a per-episode value computed from the episode's
:class:`~navbench.envs.trajectory.Trajectory`:

- path efficiency (shortest path / path driven, successful episodes) and Habitat's SoftSPL;
- smoothness (as Arena-Rosnav reports it): mean absolute jerk of speed (m/s^3) and of heading
  (rad/s^3), mean absolute change of command per step;
- pedestrians (as CrowdNav reports them): time within 0.5 m of one (s and fraction of steps)
  and the smallest separation (m);
- decision time: the agent's compute time per decision (ms);
- BARN's score: success x optimal time / clip(actual time, 4 x optimal, 8 x optimal), the
  optimal time being the shortest path at the speed limit (as the BARN Challenge's own
  evaluation script computes it, so at most 0.25).

"Shortest path" is the oracle's plan on the static map (worlds whose obstacles move have none:
the metrics that need it are undefined there, NaN).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from navbench.envs.trajectory import Trajectory
from navbench.evaluation.metric import NAN, Metric

#: The range of a ratio or a fraction.
UNIT = (0.0, 1.0)
#: The range of a magnitude (a jerk, a time): its t interval is not let below 0.
NONNEGATIVE = (0.0, math.inf)
#: A pedestrian nearer than this (m, surface to surface) is too close (CrowdNav's discomfort).
PEDESTRIAN_COMFORT_M = 0.5


def _planned(t: Trajectory) -> bool:
    return math.isfinite(t.shortest_path_m) and t.shortest_path_m > 0


def path_efficiency(t: Trajectory) -> float:
    """Shortest path / path driven (at most 1) of a successful episode; NaN for a failed or
    unplanned one."""
    if not (t.success and _planned(t)):
        return NAN
    return t.shortest_path_m / max(t.path_length_m, t.shortest_path_m)


def soft_spl(t: Trajectory) -> float:
    """SoftSPL (Habitat): progress ``max(0, 1 - d_end / d_start)`` times path efficiency,
    counted for every episode (a failure scores its progress). Distances to the goal are
    straight-line here, not geodesic."""
    if not _planned(t):
        return NAN
    start, end = (float(np.hypot(*(t.goal - t.position[i]))) for i in (0, -1))
    progress = max(0.0, 1.0 - end / start) if start > 0 else 1.0
    return progress * t.shortest_path_m / max(t.path_length_m, t.shortest_path_m)


def _mean_abs_jerk(series: np.ndarray, dt: float) -> float:
    """Mean |third finite difference| / dt^3 of a sampled series (NaN under 4 samples)."""
    if len(series) < 4 or not np.all(np.isfinite(series)):
        return NAN
    return float(np.abs(np.diff(series, n=3)).mean() / dt**3)


def speed_jerk(t: Trajectory) -> float:
    """Mean absolute jerk of the speed (m/s^3) over the episode."""
    return _mean_abs_jerk(t.speed, t.dt)


def heading_jerk(t: Trajectory) -> float:
    """Mean absolute jerk of the heading (rad/s^3), the heading unwrapped across +-pi."""
    return _mean_abs_jerk(np.unwrap(t.heading), t.dt)


def command_change(t: Trajectory) -> float:
    """Mean |change of command| from one step to the next, over both command components (in
    command units, [-1, 1]; NaN for an episode of one step)."""
    if t.steps < 2:
        return NAN
    return float(np.abs(np.diff(t.command, axis=0)).mean())


def _pedestrian_steps(t: Trajectory) -> np.ndarray | None:
    """Whether each step ended within :data:`PEDESTRIAN_COMFORT_M` of a pedestrian."""
    if t.pedestrian_gap is None or t.steps == 0:
        return None
    return t.pedestrian_gap[1:] < PEDESTRIAN_COMFORT_M


def pedestrian_close_time(t: Trajectory) -> float:
    """Time (s) spent within 0.5 m of a pedestrian (NaN without pedestrians)."""
    close = _pedestrian_steps(t)
    return NAN if close is None else float(close.sum() * t.dt)


def pedestrian_close_fraction(t: Trajectory) -> float:
    """Fraction of the steps that ended within 0.5 m of a pedestrian."""
    close = _pedestrian_steps(t)
    return NAN if close is None else float(close.mean())


def pedestrian_separation(t: Trajectory) -> float:
    """Smallest distance between the robot's and a pedestrian's surfaces (m) after each step
    (the states the close-time metrics count)."""
    if t.pedestrian_gap is None or t.steps == 0:
        return NAN
    return float(t.pedestrian_gap[1:].min())


def decision_time(t: Trajectory) -> float:
    """Mean compute time of the agent per decision (ms)."""
    return float(1000 * t.decision_s.mean()) if t.steps else NAN


def barn_score(t: Trajectory) -> float:
    """BARN's score: success x optimal time / clip(time, 4 x optimal, 8 x optimal), optimal
    time = shortest path / speed limit (0 for a failure; NaN unplanned; at most 0.25)."""
    if not _planned(t):
        return NAN
    optimal = t.shortest_path_m / t.max_speed
    return float(t.success) * optimal / float(np.clip(t.time_s, 4 * optimal, 8 * optimal))


def _declare(
    name: str,
    meaning: str,
    episode: Callable[[Trajectory], float],
    title: str,
    report: str,
    **kw: Any,
) -> Metric:
    """A field metric: a per-episode value, shown in one of ``evaluate``'s tables (``motion``
    unless ``table`` says otherwise) and in the report's navigation-metrics tables."""
    kw.setdefault("table", "motion")
    return Metric(name, meaning, title=title, report=report, episode=episode, **kw)


#: The field's metrics, in the order of their summary columns.
FIELD_METRICS: tuple[Metric, ...] = (
    _declare("path_efficiency", "shortest path (to the goal's centre) / path driven, successful"
             " episodes, at most 1 (success counts within the goal tolerance: a few drive less)",
             path_efficiency, "eff", "path efficiency", digits=2, limits=UNIT),
    _declare("soft_spl", "SoftSPL: progress to the goal x path efficiency, every episode",
             soft_spl, "sSPL", "SoftSPL", digits=2, limits=UNIT),
    _declare("barn_score", "BARN's score: success x optimal time / clip(time, 4x, 8x optimal)"
             " (at most 0.25, which every success within 4x the optimal time scores)",
             barn_score, "BARN", "BARN score", digits=2, limits=(0.0, 0.25)),
    _declare("speed_jerk_mps3", "mean absolute jerk of the speed (m/s^3)",
             speed_jerk, "jerk v", "speed jerk (m/s^3)", unit="m/s^3", limits=NONNEGATIVE),
    _declare("heading_jerk_rads3", "mean absolute jerk of the heading (rad/s^3)",
             heading_jerk, "jerk h", "heading jerk (rad/s^3)", unit="rad/s^3",
             limits=NONNEGATIVE),
    _declare("command_change", "mean |change of command| per step (command units)",
             command_change, "Δcmd", "command change", limits=NONNEGATIVE),
    _declare("pedestrian_close_s", "time within 0.5 m of a pedestrian (s)",
             pedestrian_close_time, "near s", "near pedestrian (s)", unit="s", digits=1,
             limits=NONNEGATIVE, table="pedestrians"),
    _declare("pedestrian_close_fraction", "fraction of steps within 0.5 m of a pedestrian",
             pedestrian_close_fraction, "near %", "near pedestrian (% of steps)",
             scale=100.0, digits=1, limits=UNIT, table="pedestrians"),
    _declare("min_pedestrian_separation_m", "smallest robot-pedestrian separation (m)",
             pedestrian_separation, "sep m", "min pedestrian separation (m)", unit="m",
             table="pedestrians"),
    _declare("decision_ms", "the agent's compute time per decision (ms): its call's wall "
             "time shared among the robots it acted for (this machine's, at that moment: compare"
             " it only within one evaluation)", decision_time, "ms",
             "decision time (ms)", unit="ms", digits=3, limits=NONNEGATIVE),
)  # fmt: skip
