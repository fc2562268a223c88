"""Paired comparisons of two report rows on the same held-out scenarios.

For a pair (A, B) and a *scope* (a family of conditions, e.g. the clean conditions at 100,
150 and 200 obstacles; each condition is a *task*, as rliable calls them), these statistics,
each with a 95 % percentile interval from one two-level bootstrap
(:mod:`~navbench.reporting.bootstrap`: in each replicate each row's seeds are resampled once
for every task of the scope, independently for A and B, since seed k of A and seed k of B are
different agents; then each task's scenarios, *the same draw for both rows*, the pairing;
rliable's stratified bootstrap resamples runs only, so this one is written here):

- the **difference** in success, A minus B, in percentage points: the mean over tasks of A's
  mean success minus B's on the same scenarios, with a second test over seeds alone beside
  it (:mod:`~navbench.reporting.seed_tests`: Welch's t interval and a permutation p-value);
- the **probability of improvement** P(A > B) as rliable defines it: per task, the chance that
  a random seed of A has a higher success rate than a random seed of B (ties count half; the
  Mann-Whitney U statistic over ``n_A * n_B``, :func:`scipy.stats.mannwhitneyu`), averaged
  over tasks;
- the **interquartile mean** (IQM) of each row's per-seed success rates over the scope's
  seeds and tasks (:func:`scipy.stats.trim_mean` at 25 %);
- under faults and sensor noise, the **drop difference**: A's drop from its own clean success
  at the same place minus B's (:mod:`~navbench.reporting.retention`), with the same second
  test.

The point estimates of P(A > B) and the IQM are checked against rliable's in the tests.
"""

from __future__ import annotations

import zlib
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any, Literal

import numpy as np
from scipy import stats

from navbench.evaluation.conditions import Condition
from navbench.evaluation.stats import wilson_interval
from navbench.reporting.bootstrap import (
    REPLICATES,
    Estimate,
    drawn_rates,
    scenario_weights,
    seed_draws,
    task_mean,
)
from navbench.reporting.outcomes import RowOutcomes
from navbench.reporting.pairing import MIN_SEEDS_FOR_IMPROVEMENT, paired, resolve_label
from navbench.reporting.retention import DropDifference, drop_difference
from navbench.reporting.seed_tests import agree_about_zero, permutation_p, welch_interval

#: The scopes of a comparison, in report order.
SCOPES = ("clean", "sensor noise", "runaway", "delay")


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
    #: the second test of the difference (:mod:`~navbench.reporting.seed_tests`): Welch's t
    #: interval over the seeds' scores (pp) and the permutation p-value; None where a side has
    #: too few seeds
    welch: Estimate | None = None
    p_permutation: float | None = None
    #: A's drop from its clean success minus B's (pp; :mod:`~navbench.reporting.retention`),
    #: with the same second test; None in the clean scope or without the clean references
    drop_difference: Estimate | None = None
    drop_welch: Estimate | None = None
    drop_p: float | None = None

    @property
    def tests_agree(self) -> bool | None:
        """Whether the bootstrap, Welch's interval and the permutation test say the same
        about a zero difference in success (None: no second test)."""
        return agree_about_zero(self.difference, self.welch, self.p_permutation)

    @property
    def drop_tests_agree(self) -> bool | None:
        """The same for the drop difference (None: no drop difference or no second test)."""
        if self.drop_difference is None:
            return None
        return agree_about_zero(self.drop_difference, self.drop_welch, self.drop_p)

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
    picks_a = seed_draws(len(seeds_a), replicates, rng)  # one draw per replicate, every task
    picks_b = seed_draws(len(seeds_b), replicates, rng)
    diffs, improvements, scores_a, scores_b = [], [], [], []
    point_a, point_b, played_a, played_b = [], [], [], []
    for cond in tasks:
        sa, sb = a.success(cond, seeds_a), b.success(cond, seeds_b)
        played_a.append(sa)
        played_b.append(sb)
        weights = scenario_weights(sa.shape[1], replicates, rng)  # one draw for both rows
        ra, rb = drawn_rates(sa, weights, picks_a), drawn_rates(sb, weights, picks_b)
        diffs.append((ra.mean(axis=1) - rb.mean(axis=1), sa.mean() - sb.mean()))
        improvements.append((_improvement(ra, rb), _improvement(sa.mean(1), sb.mean(1))))
        scores_a.append(ra)
        scores_b.append(rb)
        point_a.append(sa.mean(axis=1))
        point_b.append(sb.mean(axis=1))
    scores = (np.mean(point_a, axis=0), np.mean(point_b, axis=0))
    drop = drop_difference(a, b, tasks, (seeds_a, seeds_b), replicates)
    return Comparison(
        a.label,
        b.label,
        scope,
        tuple(tasks),
        len(seeds_a),
        len(seeds_b),
        min(a.played(cond) for cond in tasks),
        task_mean(diffs, 100.0),
        task_mean(improvements, 1.0),
        _iqm(point_a, scores_a, played_a),
        _iqm(point_b, scores_b, played_b),
        **_second_tests(scores, drop, f"{key}|seeds"),
    )


def _second_tests(
    scores: tuple[np.ndarray, np.ndarray], drop: DropDifference | None, key: str
) -> dict[str, Any]:
    """The :class:`Comparison` fields of the second test: Welch's interval and the permutation
    p-value of the per-seed scores, and with ``drop`` the drop difference and the same test of
    the per-seed drops (the permutations' generators seeded by ``key``)."""
    out: dict[str, Any] = {
        "welch": welch_interval(*scores),
        "p_permutation": permutation_p(*scores, key),
    }
    if drop is not None:
        out |= {
            "drop_difference": drop.estimate,
            "drop_welch": welch_interval(drop.drops_a, drop.drops_b, limit=2.0),  # drops: -1-1
            "drop_p": permutation_p(drop.drops_a, drop.drops_b, f"{key}|drop"),
        }
    return out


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
            if found[0] == found[1]:
                raise ValueError(
                    f"--compare: {text!r} compares row {found[0]!r} with itself; give two rows"
                )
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
    return task_mean([(rates.mean(axis=1), success.mean())], 100.0)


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
    weights = scenario_weights(success.shape[1], replicates, rng)
    return drawn_rates(success, weights, seed_draws(len(success), replicates, rng)), success


def _improvement(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """P(a > b) over the last axis of each (ties half): U / (n_a * n_b)."""
    u = stats.mannwhitneyu(a, b, axis=-1, method="asymptotic").statistic
    return np.asarray(u) / (a.shape[-1] * b.shape[-1])


def _iqm(
    points: list[np.ndarray], replicates: list[np.ndarray], played: list[np.ndarray]
) -> Estimate:
    """The interquartile mean (%) of per-seed rates over seeds and tasks; where every episode
    ``played`` ((seeds, scenarios) successes per task) is a success or every one a failure
    (one baseline seed at 100 %, say), so the bootstrap is a point, the Wilson interval of them
    all pooled, as the tables' cells have it, never a zero-width one."""
    value = stats.trim_mean(np.concatenate(points), 0.25)
    resampled = stats.trim_mean(np.concatenate(replicates, axis=1), 0.25, axis=1)
    low, high = np.quantile(resampled, [0.025, 0.975])
    wins, episodes = sum(int(p.sum()) for p in played), sum(p.size for p in played)
    if low == high and wins in (0, episodes):  # every episode alike (a trimmed seed may not be)
        low, high = wilson_interval(wins, episodes)
    return Estimate(100 * float(value), 100 * float(low), 100 * float(high))


def task_label(cond: Condition) -> str:
    """A condition as the comparisons table shows it, e.g. ``150 obst., runaway 0.1``."""
    return Condition(*cond).described(noise="sensor noise")
