"""Robustness as retention: how much of its own clean success an agent keeps under a fault or
sensor noise.

A condition with a fault or sensor noise has a *clean reference*: the clean condition at the
same place (obstacle count, map). A row's **drop** there is its clean success minus its success
under the condition, in percentage points, and its **ratio** the success under the condition
over the clean success; both are of the same agents on the same scenarios (navbench evaluates
every condition of a place on the same scenario seeds), so the bootstrap draws each replicate's
seeds once and each task's scenarios once for both conditions (:mod:`~.bootstrap`). Comparing
two rows, the **drop difference** is A's drop minus B's (negative: A keeps more of its clean
success), paired on the scenarios as the success difference is.
"""

from __future__ import annotations

import csv
import io
import zlib
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from navbench.evaluation.conditions import Condition
from navbench.reporting.bootstrap import (
    REPLICATES,
    Estimate,
    drawn_rates,
    scenario_weights,
    seed_draws,
    task_mean,
)
from navbench.reporting.outcomes import RowOutcomes


def reference(cond: Condition) -> Condition:
    """The clean condition at ``cond``'s place (its obstacle count and map)."""
    cond = Condition(*cond)
    return Condition(cond.obstacles, "none", 0.0, 0.0, cond.map)


def has_reference(row: RowOutcomes, cond: Condition) -> bool:
    """Whether ``row`` played ``cond``'s clean reference on the same scenarios as ``cond``."""
    ref = reference(cond)
    if Condition(*cond).clean or ref not in row.conditions or cond not in row.conditions:
        return False
    return row.first[ref] == row.first[cond] and row.played(ref) == row.played(cond) > 0


@dataclass(frozen=True)
class Retention:
    """One row's retention in one condition: its clean success at the place and under the
    condition (%), the drop (pp) and the ratio (0-1), each with its 95 % interval."""

    label: str
    condition: Condition
    seeds: int
    clean: Estimate
    under: Estimate
    drop: Estimate
    ratio: Estimate


def retention(row: RowOutcomes, cond: Condition, replicates: int = REPLICATES) -> Retention:
    """``row``'s retention in ``cond`` (which :func:`has_reference`), by the seeds evaluated
    in both conditions; the bootstrap is seeded by the row and the condition."""
    ref = reference(cond)
    seeds = row.seeds([ref, cond])
    rng = np.random.default_rng(zlib.crc32(f"retention|{row.label}|{cond}".encode()))
    clean, under = row.success(ref, seeds), row.success(cond, seeds)
    picks = seed_draws(len(seeds), replicates, rng)
    weights = scenario_weights(clean.shape[1], replicates, rng)  # one draw for both
    rc = drawn_rates(clean, weights, picks).mean(axis=1)
    ru = drawn_rates(under, weights, picks).mean(axis=1)
    ratio = np.divide(ru, rc, out=np.full_like(ru, np.nan), where=rc > 0)
    c, u = clean.mean(), under.mean()
    return Retention(
        row.label,
        Condition(*cond),
        len(seeds),
        task_mean([(rc, c)], 100.0),
        task_mean([(ru, u)], 100.0),
        task_mean([(rc - ru, c - u)], 100.0),
        _ratio(ratio, u / c if c > 0 else float("nan")),
    )


def retention_rows(rows: Sequence[RowOutcomes], replicates: int = REPLICATES) -> list[Retention]:
    """Every row's retention in every condition with a clean reference, row by row."""
    return [
        retention(row, cond, replicates)
        for row in rows
        for cond in sorted(row.conditions)
        if has_reference(row, cond)
    ]


@dataclass(frozen=True)
class DropDifference:
    """A's drop minus B's (pp, with its 95 % interval) and each seed's own drop (0-1, mean over
    the tasks), the second test's observations."""

    estimate: Estimate
    drops_a: np.ndarray
    drops_b: np.ndarray


def drop_difference(
    a: RowOutcomes,
    b: RowOutcomes,
    tasks: Sequence[Condition],
    seeds: tuple[Sequence[str], Sequence[str]],
    replicates: int = REPLICATES,
) -> DropDifference | None:
    """A's drop minus B's (pp), mean over ``tasks``, by the given seeds of each, with its 95 %
    interval (seeds drawn once per replicate for every task, each task's scenarios once for
    both rows and both conditions), and each seed's drop; None unless both rows have every
    task's clean reference on the same scenarios, for every one of the given seeds."""
    if not tasks or not all(has_reference(r, t) for r in (a, b) for t in tasks):
        return None
    for row, chosen in zip((a, b), seeds, strict=True):
        if not set(chosen) <= set(row.seeds([reference(t) for t in tasks])):
            return None  # a seed evaluated under the condition but not clean: it has no drop
    rng = np.random.default_rng(zlib.crc32(f"drop|{a.label}|{b.label}|{tasks}".encode()))
    picks = [seed_draws(len(s), replicates, rng) for s in seeds]
    per_task = []
    per_seed: tuple[list[np.ndarray], list[np.ndarray]] = ([], [])
    for cond in tasks:
        weights = scenario_weights(a.played(cond), replicates, rng)
        drawn, point = [], []
        for row, chosen, pick, mine in zip((a, b), seeds, picks, per_seed, strict=True):
            clean, under = row.success(reference(cond), chosen), row.success(cond, chosen)
            rates = drawn_rates(clean, weights, pick) - drawn_rates(under, weights, pick)
            drawn.append(rates.mean(axis=1))
            point.append(clean.mean() - under.mean())
            mine.append(clean.mean(axis=1) - under.mean(axis=1))
        per_task.append((drawn[0] - drawn[1], point[0] - point[1]))
    drops_a, drops_b = (np.mean(mine, axis=0) for mine in per_seed)
    return DropDifference(task_mean(per_task, 100.0), drops_a, drops_b)


def _ratio(replicates: np.ndarray, point: float) -> Estimate:
    kept = replicates[np.isfinite(replicates)]
    if kept.size == 0:
        return Estimate(point, float("nan"), float("nan"))
    low, high = np.quantile(kept, [0.025, 0.975])
    return Estimate(point, float(low), float(high))


def retention_markdown(items: Sequence[Retention]) -> str:
    """The retention table as a Markdown section (empty without rows)."""
    if not items:
        return ""
    out = [
        "## Retention (each row against its own clean success)",
        "",
        "Clean: success at the same place without faults or sensor noise; under: success in "
        "the condition, on the same scenarios; drop: clean minus under (pp); ratio: under / "
        "clean. 95 % intervals: the two-level bootstrap (seeds, then scenarios, one draw for "
        "both conditions).",
        "",
        "| row | condition | seeds | clean (%) | under (%) | drop (pp) | ratio |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in items:
        ratio = f"{r.ratio.value:.2f} [{r.ratio.low:.2f}, {r.ratio.high:.2f}]"
        out.append(
            f"| {r.label} | {r.condition.described(noise='sensor noise')} | {r.seeds} | "
            f"{r.clean} | {r.under} | {r.drop} | {ratio} |"
        )
    return "\n".join(out) + "\n"


def retention_csv(items: Sequence[Retention]) -> str:
    """The retention table as CSV, one line per row and condition."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    parts = ("value", "low", "high")
    named = ("clean_pct", "under_pct", "drop_pp", "ratio")
    writer.writerow(["row", "condition", "seeds", *(f"{n}_{p}" for n in named for p in parts)])
    for r in items:
        estimates = (r.clean, r.under, r.drop, r.ratio)
        numbers = [f"{x:.4f}" for e in estimates for x in (e.value, e.low, e.high)]
        writer.writerow([r.label, r.condition.described(noise="sensor noise"), r.seeds, *numbers])
    return buffer.getvalue()
