"""Which report row each training run belongs to: runs of one report group, or of one name
and one configuration apart from seeds and where they ran, share a row."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from navbench.evaluation.conditions import parse_metric
from navbench.spec import RUNTIME_FIELDS
from navbench.tracking import GROUP_TAG, KIND_TAG

#: Parameter prefixes that do not make two trainings different report rows: their seeds,
#: where and how fast they ran (:data:`~navbench.spec.RUNTIME_FIELDS`, all of ``tracking``),
#: what they were evaluated with.
NOT_CONFIGURATION = ("train.seeds", "tracking.", "eval.", *RUNTIME_FIELDS)


def training_row_keys(runs: Sequence[Any]) -> dict[str, str]:
    """The report row of each training run: runs of one report group (tag
    ``navbench.group``, set by ``tracking.group`` and by campaigns) share a row, and so do runs
    with the same name and the same spec apart from their seeds (and where they were tracked
    and on which device); a row holds all their seeds. A seed evaluated again in another
    training run goes to another row, so it is reported twice, never averaged (a run that never
    got as far as an evaluation, such as a killed worker's, takes no seed's place)."""
    seeds: dict[str, set[str]] = {}  # the evaluated seeds of each training run
    for run in runs:
        evaluated = any(parse_metric(key) is not None for key in run.data.metrics)
        if run.data.tags.get(KIND_TAG) == "seed" and evaluated:
            parent = run.data.tags.get("mlflow.parentRunId", "")
            seeds.setdefault(parent, set()).add(run.data.tags.get("seed", "-"))
    groups: dict[str, list[str]] = {}
    for run in runs:
        if run.data.tags.get(KIND_TAG) != "train":
            continue
        config = sorted(
            (k, v) for k, v in run.data.params.items() if not k.startswith(NOT_CONFIGURATION)
        )
        name = run.info.run_name or run.info.run_id
        group = run.data.tags.get(GROUP_TAG)
        key = f"group:{group}" if group else f"train:{name}:{config}"
        groups.setdefault(key, []).append(run.info.run_id)
    keys: dict[str, str] = {}
    for group, members in groups.items():
        rows: list[set[str]] = []  # the seeds of each row of this configuration, oldest first
        for member in members:
            mine = seeds.get(member, set())
            free = next((i for i, taken in enumerate(rows) if not taken & mine), None)
            if free is None:  # a seed trained again: a row of its own
                rows.append(set())
                free = len(rows) - 1
            rows[free] |= mine
            keys[member] = f"{group}:{free}"
    return keys
