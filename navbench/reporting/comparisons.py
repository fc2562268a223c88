"""Paired comparisons of two report rows on the same held-out scenarios.

For a pair (A, B) and a *scope* (a family of conditions, e.g. the clean conditions at 100,
150 and 200 obstacles; each condition is a *task*, as rliable calls them), three statistics,
each with a 95 % percentile interval from one stratified bootstrap:

- the **difference** in success, A minus B, in percentage points: the mean over tasks of A's
  mean success minus B's on the same scenarios;
- the **probability of improvement** P(A > B) as rliable defines it: per task, the chance that
  a random seed of A has a higher success rate than a random seed of B (ties count half; the
  Mann-Whitney U statistic over ``n_A * n_B``, :func:`scipy.stats.mannwhitneyu`), averaged
  over tasks;
- the **interquartile mean** (IQM) of each row's per-seed success rates over the scope's
  seeds and tasks (:func:`scipy.stats.trim_mean` at 25 %).

The bootstrap is stratified by task and goes two levels down: in each replicate and task,
each row's seeds are resampled (with replacement, independently: seed k of A and seed k of B
are different agents), then the scenarios are resampled, *the same draw for both rows* (the
pairing), and every resampled seed is scored on the resampled scenarios. rliable's own
bootstrap resamples runs only, so this one is written here, on numpy, in a few lines (the
point estimates are checked against rliable's in the tests).
"""

from __future__ import annotations

import csv
import io
import zlib
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats

from navbench.reporting.outcomes import RowOutcomes
from navbench.reporting.tables import ConditionKey

#: Bootstrap replicates of every interval.
REPLICATES = 2000
#: The scopes of a comparison, in report order.
SCOPES = ("clean", "sensor noise", "runaway", "delay")


@dataclass(frozen=True)
class Estimate:
    """A statistic and its 95 % interval."""

    value: float
    low: float
    high: float

    def __str__(self) -> str:
        return f"{self.value:.1f} [{self.low:.1f}, {self.high:.1f}]"


@dataclass(frozen=True)
class Comparison:
    """Row ``a`` against row ``b`` over the tasks of one scope."""

    a: str
    b: str
    scope: str
    tasks: tuple[ConditionKey, ...]
    seeds_a: int
    seeds_b: int
    episodes: int  # scenarios per task, shared by both rows
    difference: Estimate  # success of a minus b, percentage points
    improvement: Estimate  # P(a > b), 0-1
    iqm_a: Estimate  # %
    iqm_b: Estimate  # %


def scope_of(cond: ConditionKey) -> str:
    """The scope a condition belongs to: ``clean`` (no fault, no sensor noise), ``sensor
    noise``, or the fault's name (``runaway``, ``delay``)."""
    _, fault, prob, noise = cond
    if fault != "none" and prob > 0:
        return fault
    return "sensor noise" if noise > 0 else "clean"


def shared_tasks(a: RowOutcomes, b: RowOutcomes, scope: str) -> list[ConditionKey]:
    """The conditions of ``scope`` both rows were evaluated in, on the same scenarios."""
    return sorted(
        cond
        for cond in set(a.conditions) & set(b.conditions)
        if scope_of(cond) == scope
        and a.first[cond] == b.first[cond]
        and _episodes(a, cond) == _episodes(b, cond)
    )


def compare(
    a: RowOutcomes,
    b: RowOutcomes,
    tasks: Sequence[ConditionKey],
    scope: str,
    replicates: int = REPLICATES,
) -> Comparison:
    """The paired comparison of ``a`` and ``b`` over ``tasks`` (conditions both were evaluated
    in on the same scenarios; see the module docstring); the bootstrap's generator is seeded by
    the pair and the tasks, so a report is the same every time."""
    key = f"{a.label}|{b.label}|{tasks}"
    rng = np.random.default_rng(zlib.crc32(key.encode()))
    diffs, improvements, scores_a, scores_b = [], [], [], []
    point_a, point_b = [], []
    for cond in tasks:
        sa, sb = a.success(cond), b.success(cond)
        ra, rb = _resampled_rates(sa, sb, replicates, rng)
        diffs.append((ra.mean(axis=1) - rb.mean(axis=1), sa.mean() - sb.mean()))
        improvements.append((_improvement(ra, rb), _improvement(sa.mean(1), sb.mean(1))))
        scores_a.append(ra)
        scores_b.append(rb)
        point_a.append(sa.mean(axis=1))
        point_b.append(sb.mean(axis=1))
    return Comparison(
        a.label,
        b.label,
        scope,
        tuple(tasks),
        len(a.conditions[tasks[0]]),
        len(b.conditions[tasks[0]]),
        _episodes(a, tasks[0]),
        _estimate(diffs, 100.0),
        _estimate(improvements, 1.0),
        _iqm(point_a, scores_a),
        _iqm(point_b, scores_b),
    )


def compare_pairs(
    rows: Sequence[RowOutcomes],
    pairs: Sequence[tuple[str, str]],
    replicates: int = REPLICATES,
) -> list[Comparison]:
    """Every pair's comparison in every scope both rows share (rows named by label);
    ``ValueError`` naming a label that is not a row."""
    by_label = {row.label: row for row in rows}
    out = []
    for left, right in pairs:
        for label in (left, right):
            if label not in by_label:
                known = ", ".join(sorted(by_label)) or "none"
                raise ValueError(f"--compare: no evaluated row {label!r} (rows: {known})")
        for scope in SCOPES:
            tasks = shared_tasks(by_label[left], by_label[right], scope)
            if tasks:
                out.append(compare(by_label[left], by_label[right], tasks, scope, replicates))
    return out


def mean_success(row: RowOutcomes, cond: ConditionKey, replicates: int = REPLICATES) -> Estimate:
    """A row's mean success (%) in one condition, with the same two-level bootstrap (seeds,
    then scenarios) as the comparisons."""
    rng = np.random.default_rng(zlib.crc32(f"{row.label}|{cond}".encode()))
    success = row.success(cond)
    rates, _ = _resampled_rates(success, success[:1], replicates, rng)
    return _estimate([(rates.mean(axis=1), success.mean())], 100.0)


def performance_profile(
    row: RowOutcomes, cond: ConditionKey, levels: np.ndarray, replicates: int = REPLICATES
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The fraction of a row's seeds whose success rate in ``cond`` exceeds each of ``levels``
    (0-1), with its 95 % band (seeds, then scenarios, resampled): three arrays like
    ``levels``."""
    rng = np.random.default_rng(zlib.crc32(f"profile|{row.label}|{cond}".encode()))
    success = row.success(cond)
    rates, _ = _resampled_rates(success, success[:1], replicates, rng)
    above = (rates[:, :, None] > levels[None, None, :]).mean(axis=1)
    point = (success.mean(axis=1)[:, None] > levels[None, :]).mean(axis=0)
    low, high = np.quantile(above, [0.025, 0.975], axis=0)
    return point, low, high


def _resampled_rates(
    a: np.ndarray, b: np.ndarray, replicates: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Per-seed success rates of both rows in each replicate, (replicates, seeds) each: seeds
    resampled per row, scenarios resampled once for both (weights: how often each is drawn)."""
    episodes = a.shape[1]
    draws = rng.integers(0, episodes, size=(replicates, episodes))
    weights = np.zeros((replicates, episodes))
    np.add.at(weights, (np.arange(replicates)[:, None], draws), 1.0)
    out = []
    for success in (a, b):
        rates = weights @ success.T / episodes  # (replicates, seeds): every seed, resampled
        picks = rng.integers(0, success.shape[0], size=(replicates, success.shape[0]))
        out.append(np.take_along_axis(rates, picks, axis=1))
    return out[0], out[1]


def _improvement(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """P(a > b) over the last axis of each (ties half): U / (n_a * n_b)."""
    u = stats.mannwhitneyu(a, b, axis=-1, method="asymptotic").statistic
    return np.asarray(u) / (a.shape[-1] * b.shape[-1])


def _estimate(per_task: list[tuple[np.ndarray, float]], scale: float) -> Estimate:
    """The mean over tasks of a statistic and of its replicates, as an :class:`Estimate`."""
    replicates = np.mean([r for r, _ in per_task], axis=0)
    point = float(np.mean([p for _, p in per_task]))
    low, high = np.quantile(replicates, [0.025, 0.975])
    return Estimate(scale * point, scale * float(low), scale * float(high))


def _iqm(points: list[np.ndarray], replicates: list[np.ndarray]) -> Estimate:
    """The interquartile mean (%) of per-seed rates over seeds and tasks."""
    value = stats.trim_mean(np.concatenate(points), 0.25)
    resampled = stats.trim_mean(np.concatenate(replicates, axis=1), 0.25, axis=1)
    low, high = np.quantile(resampled, [0.025, 0.975])
    return Estimate(100 * float(value), 100 * float(low), 100 * float(high))


def _episodes(row: RowOutcomes, cond: ConditionKey) -> int:
    lengths = {len(codes) for codes in row.conditions[cond].values()}
    return lengths.pop() if len(lengths) == 1 else -1


def task_label(cond: ConditionKey) -> str:
    """A condition as the comparisons table shows it, e.g. ``150 obst., runaway 0.1``."""
    obstacles, fault, prob, noise = cond
    parts = [f"{obstacles} obst."]
    if fault != "none" and prob > 0:
        parts.append(f"{fault} {prob:g}")
    if noise > 0:
        parts.append(f"sensor noise {noise:g}")
    return ", ".join(parts)


def comparisons_markdown(comparisons: Sequence[Comparison]) -> str:
    """The comparisons as a Markdown section (a table and how to read it)."""
    out = [
        "## Comparisons (paired, on the same held-out scenarios)",
        "",
        "Difference: success of A minus B in percentage points, mean over the scope's tasks. "
        "P(A > B): rliable's probability of improvement. IQM: interquartile mean of the "
        "per-seed success rates over seeds and tasks (%). 95 % intervals: stratified "
        "bootstrap over seeds, then scenarios (shared by A and B).",
        "",
        "| A | B | scope | tasks | seeds A, B | difference (pp) | P(A > B) | IQM A | IQM B |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for c in comparisons:
        tasks = "; ".join(task_label(t) for t in c.tasks)
        improvement = (
            f"{c.improvement.value:.2f} [{c.improvement.low:.2f}, {c.improvement.high:.2f}]"
        )
        out.append(
            f"| {c.a} | {c.b} | {c.scope} | {tasks} | {c.seeds_a}, {c.seeds_b} | "
            f"{c.difference} | {improvement} | {c.iqm_a} | {c.iqm_b} |"
        )
    return "\n".join(out) + "\n"


def comparisons_csv(comparisons: Sequence[Comparison]) -> str:
    """The comparisons as CSV, one row per pair and scope."""
    buffer = io.StringIO()
    writer = csv.writer(buffer)
    writer.writerow(
        ["a", "b", "scope", "tasks", "seeds_a", "seeds_b", "episodes"]
        + [
            f"{name}_{part}"
            for name in ("difference_pp", "p_improvement", "iqm_a", "iqm_b")
            for part in ("value", "low", "high")
        ]
    )
    for c in comparisons:
        values = [c.difference, c.improvement, c.iqm_a, c.iqm_b]
        writer.writerow(
            [c.a, c.b, c.scope, "; ".join(task_label(t) for t in c.tasks)]
            + [c.seeds_a, c.seeds_b, c.episodes]
            + [f"{x:.4f}" for e in values for x in (e.value, e.low, e.high)]
        )
    return buffer.getvalue()
