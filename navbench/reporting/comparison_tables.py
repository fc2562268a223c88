"""The comparisons as the report writes them: ``comparisons.md`` (a table per level, how to
read it, the scenarios' notes) and ``comparisons.csv``."""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence

from navbench.reporting.bootstrap import Estimate
from navbench.reporting.comparisons import Comparison, task_label
from navbench.reporting.pairing import MIN_SEEDS_FOR_IMPROVEMENT

#: The mark of a comparison whose bootstrap and second test disagree about zero.
DISAGREE = "†"

_HOW_TO_READ = (
    "Difference: success of A minus B in percentage points, mean over the scope's tasks. "
    "P(A > B): rliable's probability of improvement. IQM: interquartile mean of the per-seed "
    "success rates over seeds and tasks (%). Drop difference: A's drop from its own clean "
    "success at the same place minus B's (pp; negative: A keeps more; faults and sensor noise "
    "only). 95 % intervals: a two-level bootstrap (in each replicate each row's seeds are "
    "resampled once for every task of the scope, then each task's scenarios, the same draw for "
    "A and B; not rliable's stratified bootstrap). Welch: the t interval of the difference of "
    "the rows' mean per-seed scores, each seed one observation; p: the permutation test of it "
    f"(seeds relabelled between A and B). {DISAGREE}: the bootstrap and the second test "
    "disagree about whether the difference is zero; read such a comparison as the more "
    "cautious of the two says."
)


def comparisons_markdown(comparisons: Sequence[Comparison]) -> str:
    """The comparisons as a Markdown section (a table per level, how to read them, the
    scenarios' notes)."""
    out = [
        "## Comparisons (paired, on the same held-out scenarios)",
        "",
        _HOW_TO_READ,
        "",
        "| A | B | scope | tasks | seeds A, B | difference (pp) | Welch (pp) | p | P(A > B) "
        "| IQM A | IQM B | drop difference (pp) | Welch (pp) | p |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for c in (c for c in comparisons if c.level == "scope"):
        tasks = "; ".join(task_label(t) for t in c.tasks)
        out.append(f"| {c.a} | {c.b} | {c.scope} | {tasks} | {_cells(c, drops=True)} |")
    clean = [c for c in comparisons if c.level == "task" and c.scope == "clean"]
    if clean:
        out += [
            "",
            "### Clean conditions one by one",
            "",
            "The clean scope's tasks on their own (comparisons.csv has every scope's, level "
            "`task`).",
            "",
            "| A | B | task | seeds A, B | difference (pp) | Welch (pp) | p | P(A > B) | IQM A "
            "| IQM B |",
            "|---|---|---|---|---|---|---|---|---|---|",
        ]
        out += [f"| {c.a} | {c.b} | {task_label(c.tasks[0])} | {_cells(c)} |" for c in clean]
    notes = [f"- {c.a} against {c.b}, {c.scope}: {note}" for c in comparisons for note in c.notes]
    if notes:
        out += ["", "Scenarios of these comparisons:", "", *notes]
    return "\n".join(out) + "\n"


def _cells(c: Comparison, drops: bool = False) -> str:
    """A comparison's numbers as table cells, from the seeds to the IQMs (and the drops)."""
    cells = [
        f"{c.seeds_a}, {c.seeds_b}",
        f"{c.difference}{'' if c.tests_agree is not False else ' ' + DISAGREE}",
        _or_dash(c.welch),
        _p_text(c.p_permutation, c),
        _improvement_text(c),
        str(c.iqm_a),
        str(c.iqm_b),
    ]
    if drops:
        mark = "" if c.drop_tests_agree is not False else " " + DISAGREE
        drop = "-" if c.drop_difference is None else f"{c.drop_difference}{mark}"
        cells += [drop, _or_dash(c.drop_welch), _p_text(c.drop_p, c)]
    return " | ".join(cells)


def _or_dash(estimate: Estimate | None) -> str:
    return "-" if estimate is None else str(estimate)


def _p_text(p: float | None, c: Comparison) -> str:
    """A permutation p-value as its cell; where the seeds are too few for it ever to fall
    below :data:`~navbench.reporting.seed_tests.ALPHA`, the least it could be beside it."""
    from navbench.reporting.seed_tests import ALPHA, smallest_p

    if p is None:
        return "-"
    text = "< 0.001" if p < 0.001 else f"{p:.3f}"
    least = smallest_p(c.seeds_a, c.seeds_b)
    if least >= ALPHA:
        text += f" (never below {least:.3f} with {c.seeds_a} and {c.seeds_b} seeds)"
    return text


def _improvement_text(c: Comparison) -> str:
    """P(A > B) with its interval, or why it is not estimated."""
    if not c.improvement_estimated:
        return f"not estimated (needs {MIN_SEEDS_FOR_IMPROVEMENT} seeds a side)"
    return f"{c.improvement.value:.2f} [{c.improvement.low:.2f}, {c.improvement.high:.2f}]"


def comparisons_csv(comparisons: Sequence[Comparison]) -> str:
    """The comparisons as CSV, one row per pair and scope (``level`` scope) or task of a scope
    (``level`` task); P(A > B) is empty where a side has fewer than
    :data:`~navbench.reporting.pairing.MIN_SEEDS_FOR_IMPROVEMENT` seeds, the second test's and
    the drop's columns where they could not be made; ``tests_agree`` is 1 where the bootstrap
    and the second test say the same about zero; ``notes`` says which tasks were cut to the
    scenarios both rows played or left out."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    parts = ("value", "low", "high")
    named = ("difference_pp", "p_improvement", "iqm_a", "iqm_b")
    writer.writerow(
        ["a", "b", "scope", "level", "tasks", "seeds_a", "seeds_b", "episodes"]
        + [f"{name}_{part}" for name in named for part in parts]
        + [f"welch_pp_{part}" for part in parts]
        + ["p_permutation", "tests_agree"]
        + [f"drop_difference_pp_{part}" for part in parts]
        + [f"drop_welch_pp_{part}" for part in parts]
        + ["drop_p_permutation", "drop_tests_agree", "notes"]
    )
    for c in comparisons:
        values = [c.difference, c.improvement, c.iqm_a, c.iqm_b]
        numbers = [f"{x:.4f}" for e in values for x in (e.value, e.low, e.high)]
        if not c.improvement_estimated:
            numbers[3:6] = ["", "", ""]  # P(A > B) with fewer seeds a side than it needs
        second = [*_numbers(c.welch), _number(c.p_permutation), _flag(c.tests_agree)]
        drop = [*_numbers(c.drop_difference), *_numbers(c.drop_welch), _number(c.drop_p)]
        tasks = "; ".join(task_label(t) for t in c.tasks)
        where = [c.a, c.b, c.scope, c.level, tasks, c.seeds_a, c.seeds_b, c.episodes]
        flags = [_flag(c.drop_tests_agree), "; ".join(c.notes)]
        writer.writerow([*where, *numbers, *second, *drop, *flags])
    return buffer.getvalue()


def _numbers(estimate: Estimate | None) -> list[str]:
    if estimate is None:
        return ["", "", ""]
    return [f"{x:.4f}" for x in (estimate.value, estimate.low, estimate.high)]


def _number(p: float | None) -> str:
    return "" if p is None else f"{p:.4f}"


def _flag(agree: bool | None) -> str:
    return "" if agree is None else str(int(agree))
