"""Which rows a comparison names and which scenarios it pairs them on.

``--compare A:B`` names rows by label, or by the name a label starts with where one row has
it (``dl-ddpg-train`` for ``dl-ddpg-train (episodes 300)``). Two rows are compared, task by
task, on the scenarios both played: rows evaluated with different episode counts from the
same first scenario share the shorter run of scenarios, and the comparison says so; a task
that cannot be paired (a row's seeds played different numbers of scenarios, or the rows share
none) is left out by name, never silently.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import replace

from navbench.evaluation.conditions import Condition
from navbench.reporting.outcomes import RowOutcomes

#: Seeds a side below which P(A > B) is not estimated: with one or two agents a side it takes
#: only a few values, and its bootstrap interval looks like a certainty it is not.
MIN_SEEDS_FOR_IMPROVEMENT = 3
#: What a label adds to a row's name to tell it apart (settings in brackets, a run id).
_TOLD_APART = re.compile(r" (\([^()]*\)|\[[0-9a-f]{8}\])$")


def row_name(label: str) -> str:
    """A label without what :func:`~navbench.reporting.rows.distinct_labels` added to it:
    ``td3-train (episodes 8) [ab12cd34]`` -> ``td3-train``."""
    while _TOLD_APART.search(label):
        label = _TOLD_APART.sub("", label)
    return label


def resolve_label(name: str, labels: Sequence[str]) -> str | None:
    """The label ``name`` means: itself, or the one label whose row name is ``name``; None
    when there is none; ``ValueError`` naming ``--compare`` and the candidates when several
    rows have that name."""
    if name in labels:
        return name
    matches = [label for label in labels if row_name(label) == name]
    if len(matches) > 1:
        listed = "; ".join(matches)
        raise ValueError(f"--compare: {name!r} names {len(matches)} rows ({listed}); give one")
    return matches[0] if matches else None


def paired(a: RowOutcomes, b: RowOutcomes) -> tuple[RowOutcomes, RowOutcomes, dict]:
    """``a`` and ``b`` cut to the scenarios both played in each condition both were evaluated
    in, and the notes on what was cut or left out, by condition."""
    notes: dict[Condition, str] = {}
    cut_a = replace(a, conditions={}, first={})
    cut_b = replace(b, conditions={}, first={})
    for cond in sorted(set(a.conditions) & set(b.conditions)):
        na, nb = a.played(cond), b.played(cond)
        uneven = [row.label for row, n in ((a, na), (b, nb)) if n == 0]
        if uneven:
            notes[cond] = f"left out: the seeds of {uneven[0]} played different scenario counts"
            continue
        start = max(a.first[cond], b.first[cond])
        end = min(a.first[cond] + na, b.first[cond] + nb)
        if end <= start:
            notes[cond] = (
                f"left out: no scenario in common ({a.label} played {a.first[cond]} on, "
                f"{b.label} {b.first[cond]} on)"
            )
            continue
        if (na, nb) != (end - start,) * 2:
            notes[cond] = (
                f"compared on the {end - start} scenarios both played ({a.label} played {na},"
                f" {b.label} {nb})"
            )
        for row, cut in ((a, cut_a), (b, cut_b)):
            offset = start - row.first[cond]
            for seed, codes in row.conditions[cond].items():
                cut.add(cond, seed, codes[offset : offset + end - start], start)
    return cut_a, cut_b, notes
