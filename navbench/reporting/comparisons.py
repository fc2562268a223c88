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

The bootstrap goes two levels down. In each replicate, each row's seeds are resampled once
(with replacement, independently for A and B: seed k of A and seed k of B are different
agents), and the same draw serves every task of the scope, since one agent plays them all;
then, in each task, the scenarios are resampled, *the same draw for both rows* (the pairing),
and every drawn seed is scored on the drawn scenarios. rliable's own
bootstrap resamples runs only, so this one is written here, on numpy, in a few lines (the
point estimates are checked against rliable's in the tests).
"""

from __future__ import annotations

import csv
import io
import zlib
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Literal

import numpy as np
from scipy import stats

from navbench.evaluation.conditions import Condition
from navbench.reporting.outcomes import RowOutcomes
from navbench.reporting.pairing import MIN_SEEDS_FOR_IMPROVEMENT, paired, resolve_label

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
    """Row ``a`` against row ``b`` over the tasks of one scope (``level`` "scope") or over one
    task of it, by the scope's seeds (``level`` "task")."""

    a: str
    b: str
    scope: str
    tasks: tuple[Condition, ...]
    seeds_a: int
    seeds_b: int
    episodes: int  # scenarios per task, shared by both rows
    difference: Estimate  # success of a minus b, percentage points
    improvement: Estimate  # P(a > b), 0-1
    iqm_a: Estimate  # %
    iqm_b: Estimate  # %
    level: Literal["scope", "task"] = "scope"
    notes: tuple[str, ...] = ()  # which tasks were cut to shared scenarios or left out

    @property
    def improvement_estimated(self) -> bool:
        """Whether each side has the seeds P(A > B) needs (:data:`MIN_SEEDS_FOR_IMPROVEMENT`)."""
        return min(self.seeds_a, self.seeds_b) >= MIN_SEEDS_FOR_IMPROVEMENT


def scope_of(cond: Condition) -> str:
    """The scope a condition belongs to: ``clean`` (no fault, no sensor noise), ``sensor
    noise``, or the fault's name (``runaway``, ``delay``)."""
    _, fault, prob, noise = tuple(cond)[:4]  # a map (the fifth) is no scope
    if fault != "none" and prob > 0:
        return fault
    return "sensor noise" if noise > 0 else "clean"


def shared_tasks(a: RowOutcomes, b: RowOutcomes, scope: str) -> list[Condition]:
    """The conditions of ``scope`` both rows were evaluated in, on the same scenarios."""
    return sorted(
        cond
        for cond in set(a.conditions) & set(b.conditions)
        if scope_of(cond) == scope
        and a.first[cond] == b.first[cond]
        and a.played(cond) == b.played(cond) > 0
    )


def compare(
    a: RowOutcomes,
    b: RowOutcomes,
    tasks: Sequence[Condition],
    scope: str,
    replicates: int = REPLICATES,
    seeds_of: Sequence[Condition] | None = None,
) -> Comparison:
    """The paired comparison of ``a`` and ``b`` over ``tasks`` (conditions both were evaluated
    in on the same scenarios; see the module docstring) by the seeds evaluated in every task of
    ``seeds_of`` (default ``tasks``; a task of a scope is compared on the scope's seeds); the
    bootstrap's generator is seeded by the pair and the tasks, so a report is the same every
    time."""
    key = f"{a.label}|{b.label}|{tasks}"
    rng = np.random.default_rng(zlib.crc32(key.encode()))
    seeds_a, seeds_b = a.seeds(seeds_of or tasks), b.seeds(seeds_of or tasks)
    if not seeds_a or not seeds_b:
        raise ValueError(f"--compare: {a.label}:{b.label}: no seed evaluated in every {scope} task")
    picks_a = _seed_draws(len(seeds_a), replicates, rng)  # one draw per replicate, every task
    picks_b = _seed_draws(len(seeds_b), replicates, rng)
    diffs, improvements, scores_a, scores_b = [], [], [], []
    point_a, point_b = [], []
    for cond in tasks:
        sa, sb = a.success(cond, seeds_a), b.success(cond, seeds_b)
        weights = _scenario_weights(sa.shape[1], replicates, rng)  # one draw for both rows
        ra, rb = _rates(sa, weights, picks_a), _rates(sb, weights, picks_b)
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
        len(seeds_a),
        len(seeds_b),
        min(a.played(cond) for cond in tasks),
        _estimate(diffs, 100.0),
        _estimate(improvements, 1.0),
        _iqm(point_a, scores_a),
        _iqm(point_b, scores_b),
    )


def compare_pairs(
    rows: Sequence[RowOutcomes],
    pairs: Sequence[tuple[str, str]],
    replicates: int = REPLICATES,
    per_task: bool = False,
) -> list[Comparison]:
    """Every pair's comparison in every scope both rows share (rows named by label), on the
    scenarios both played (:func:`~navbench.reporting.pairing.paired`), and with ``per_task``
    each task of a scope of several on its own (``level`` "task", after its scope);
    ``ValueError`` naming a label that is not a row."""
    by_label = {row.label: row for row in rows}
    check_labels(pairs, list(by_label))
    out = []
    for left, right in pairs:
        a, b, notes = paired(by_label[left], by_label[right])
        said = {c: f"{task_label(c)}: {n}" for c, n in notes.items()}
        mine = []
        for scope in SCOPES:
            tasks = shared_tasks(a, b, scope)
            if not tasks:
                continue
            scope_notes = tuple(said[c] for c in said if scope_of(c) == scope)
            mine.append(replace(compare(a, b, tasks, scope, replicates), notes=scope_notes))
            if per_task and len(tasks) > 1:
                mine += [
                    replace(
                        compare(a, b, [task], scope, replicates, tasks),
                        level="task",
                        notes=(said[task],) if task in said else (),
                    )
                    for task in tasks
                ]
        compared = {c.scope for c in mine}
        unpaired = tuple(
            f"{scope_of(c)}: {n}" for c, n in said.items() if scope_of(c) not in compared
        )
        if not mine:
            why = "; ".join(said.values())
            raise ValueError(
                f"--compare: {left}:{right}: no condition both were evaluated in on shared "
                f"scenarios{f' ({why})' if why else ''}"
            )
        # a scope none of whose tasks could be paired is named beside the pair's first one
        mine[0] = replace(mine[0], notes=mine[0].notes + unpaired)
        out += mine
    return out


def check_labels(pairs: Sequence[tuple[str, str]], labels: Sequence[str]) -> None:
    """``ValueError`` naming ``--compare`` and the rows there are, for a label of ``pairs``
    not among ``labels``."""
    for label in (name for pair in pairs for name in pair):
        if label not in labels:
            known = ", ".join(sorted(labels)) or "none"
            raise ValueError(f"--compare: no evaluated row {label!r} (rows: {known})")


def parse_pair(text: str, labels: Sequence[str]) -> tuple[str, str]:
    """``A:B`` as the pair (A, B) of two of ``labels`` (which may hold ``:`` themselves, as a
    ``module:function`` agent's do; a row may be named without what tells it apart from rows
    of other names, :func:`~navbench.reporting.pairing.resolve_label`); ``ValueError`` naming
    ``--compare`` otherwise."""
    splits = [(text[:i], text[i + 1 :]) for i, c in enumerate(text) if c == ":"]
    ambiguous: list[ValueError] = []
    for left, right in splits:
        try:
            found = resolve_label(left, labels), resolve_label(right, labels)
        except ValueError as error:  # a name of several rows: another split may still do
            ambiguous.append(error)
            continue
        if found[0] is not None and found[1] is not None:
            return found[0], found[1]
    if ambiguous:
        raise ambiguous[0]
    if not splits or not all(splits[0]):
        raise ValueError(f"--compare: expected A:B (two row labels), got {text!r}")
    check_labels([splits[0]], labels)
    raise ValueError(f"--compare: expected A:B (two row labels), got {text!r}")


def mean_success(row: RowOutcomes, cond: Condition, replicates: int = REPLICATES) -> Estimate:
    """A row's mean success (%) in one condition, with the same two-level bootstrap (seeds,
    then scenarios) as the comparisons."""
    rng = np.random.default_rng(zlib.crc32(f"{row.label}|{cond}".encode()))
    rates, success = _resampled(row, cond, replicates, rng)
    return _estimate([(rates.mean(axis=1), success.mean())], 100.0)


def performance_profile(
    row: RowOutcomes, cond: Condition, levels: np.ndarray, replicates: int = REPLICATES
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The fraction of a row's seeds whose success rate in ``cond`` exceeds each of ``levels``
    (0-1), with its 95 % band (seeds, then scenarios, resampled): three arrays like
    ``levels``."""
    rng = np.random.default_rng(zlib.crc32(f"profile|{row.label}|{cond}".encode()))
    rates, success = _resampled(row, cond, replicates, rng)
    above = (rates[:, :, None] > levels[None, None, :]).mean(axis=1)
    point = (success.mean(axis=1)[:, None] > levels[None, :]).mean(axis=0)
    low, high = np.quantile(above, [0.025, 0.975], axis=0)
    return point, low, high


def _resampled(
    row: RowOutcomes, cond: Condition, replicates: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """One row's per-seed success rates in ``cond`` in each replicate (replicates, seeds) and
    its (seeds, scenarios) successes."""
    success = row.success(cond)
    weights = _scenario_weights(success.shape[1], replicates, rng)
    return _rates(success, weights, _seed_draws(len(success), replicates, rng)), success


def _seed_draws(seeds: int, replicates: int, rng: np.random.Generator) -> np.ndarray:
    """Seed indices drawn with replacement, (replicates, seeds)."""
    return rng.integers(0, seeds, size=(replicates, seeds))


def _scenario_weights(episodes: int, replicates: int, rng: np.random.Generator) -> np.ndarray:
    """How often each scenario is drawn (with replacement) in each replicate, (replicates,
    episodes)."""
    draws = rng.integers(0, episodes, size=(replicates, episodes))
    weights = np.zeros((replicates, episodes))
    np.add.at(weights, (np.arange(replicates)[:, None], draws), 1.0)
    return weights


def _rates(success: np.ndarray, weights: np.ndarray, picks: np.ndarray) -> np.ndarray:
    """The success rates of the drawn seeds on the drawn scenarios, (replicates, seeds)."""
    every = weights @ success.T / success.shape[1]  # every seed under each replicate's draw
    return np.take_along_axis(every, picks, axis=1)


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


def task_label(cond: Condition) -> str:
    """A condition as the comparisons table shows it, e.g. ``150 obst., runaway 0.1``."""
    return Condition(*cond).described(noise="sensor noise")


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
    for c in (c for c in comparisons if c.level == "scope"):
        tasks = "; ".join(task_label(t) for t in c.tasks)
        out.append(
            f"| {c.a} | {c.b} | {c.scope} | {tasks} | {c.seeds_a}, {c.seeds_b} | "
            f"{c.difference} | {_improvement_text(c)} | {c.iqm_a} | {c.iqm_b} |"
        )
    clean = [c for c in comparisons if c.level == "task" and c.scope == "clean"]
    if clean:
        out += [
            "",
            "### Clean conditions one by one",
            "",
            "The clean scope's tasks on their own (comparisons.csv has every scope's, level "
            "`task`).",
            "",
            "| A | B | task | seeds A, B | difference (pp) | P(A > B) | IQM A | IQM B |",
            "|---|---|---|---|---|---|---|---|",
        ]
        out += [
            f"| {c.a} | {c.b} | {task_label(c.tasks[0])} | {c.seeds_a}, {c.seeds_b} | "
            f"{c.difference} | {_improvement_text(c)} | {c.iqm_a} | {c.iqm_b} |"
            for c in clean
        ]
    notes = [f"- {c.a} against {c.b}, {c.scope}: {note}" for c in comparisons for note in c.notes]
    if notes:
        out += ["", "Scenarios of these comparisons:", "", *notes]
    return "\n".join(out) + "\n"


def _improvement_text(c: Comparison) -> str:
    """P(A > B) with its interval, or why it is not estimated."""
    if not c.improvement_estimated:
        return f"not estimated (needs {MIN_SEEDS_FOR_IMPROVEMENT} seeds a side)"
    return f"{c.improvement.value:.2f} [{c.improvement.low:.2f}, {c.improvement.high:.2f}]"


def comparisons_csv(comparisons: Sequence[Comparison]) -> str:
    """The comparisons as CSV, one row per pair and scope (``level`` scope) or task of a scope
    (``level`` task); P(A > B) is empty where a side has fewer than
    :data:`~navbench.reporting.pairing.MIN_SEEDS_FOR_IMPROVEMENT` seeds, ``notes`` says which
    tasks were cut to the scenarios both rows played or left out."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(
        ["a", "b", "scope", "level", "tasks", "seeds_a", "seeds_b", "episodes"]
        + [
            f"{name}_{part}"
            for name in ("difference_pp", "p_improvement", "iqm_a", "iqm_b")
            for part in ("value", "low", "high")
        ]
        + ["notes"]
    )
    for c in comparisons:
        values = [c.difference, c.improvement, c.iqm_a, c.iqm_b]
        numbers = [f"{x:.4f}" for e in values for x in (e.value, e.low, e.high)]
        if not c.improvement_estimated:
            numbers[3:6] = ["", "", ""]  # P(A > B) with fewer seeds a side than it needs
        tasks = "; ".join(task_label(t) for t in c.tasks)
        where = [c.a, c.b, c.scope, c.level, tasks, c.seeds_a, c.seeds_b, c.episodes]
        writer.writerow([*where, *numbers, "; ".join(c.notes)])
    return buffer.getvalue()
