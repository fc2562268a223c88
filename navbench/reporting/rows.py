"""The report's rows, from what MLflow holds: which runs make a row, what each seed measured
in each condition, and labels that tell rows apart.

Rows are the training runs of an experiment (one row per parent run, labelled by its run name;
its seeds are the child runs; its variant, e.g. ``dl-td3`` for TD3 with replay noise, picks
the paper's row beside it) and the baselines and outside agents evaluated there. A seed's
results come from the ``eval/obstacles_<n>/<fault>_<p>/noise_<s>/<statistic>`` metrics that
``navbench evaluate`` logged to its run. A condition is one value per seed wherever it
appears: a fault at probability 0 is the clean condition, so when a seed was evaluated clean
and again at fault probability 0, the newest evaluation is the one every table uses, and the
row's :attr:`ReportRow.notes` say so.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from navbench.evaluation.conditions import (
    Condition,
    evaluation_metrics,
    legacy_renames,
    map_label,
)
from navbench.evaluation.map_identity import tagged_fingerprints
from navbench.evaluation.targets import SOURCE_TAG
from navbench.evaluation.world_label import EVAL_ENV_TAG, read_world_label
from navbench.redaction import mask_uri
from navbench.reporting.pooling import pooled_conditions, uneven_pools
from navbench.reporting.replaced import Replaced
from navbench.reporting.row_keys import NOT_CONFIGURATION, training_row_keys
from navbench.spec.keys import did_you_mean
from navbench.tracking import KIND_TAG, VARIANT_TAG, Tracker, TrackingError

#: Kinds of evaluation runs of their own (deterministic controllers, one row per agent).
OWN_RUNS = ("baseline", "external")
#: At most this many differing settings name a row apart from rows of the same name.
LABEL_SETTINGS = 3


@dataclass(frozen=True)
class SeedResult:
    """One seed's evaluation of one condition (from MLflow)."""

    run_id: str
    seed: str
    stats: dict[str, float]


@dataclass
class ReportRow:
    """A training run (or baseline evaluation) and its seeds' results per condition."""

    label: str
    algo: str
    run_id: str
    kind: str
    variant: str = ""
    conditions: dict[Condition, list[SeedResult]] = field(default_factory=dict)
    run_ids: list[str] = field(default_factory=list)  # the training runs that gave seeds
    worlds: set[str] = field(default_factory=set)  # where it was evaluated (world_label)
    notes: list[str] = field(default_factory=list)  # which evaluation a cell uses, and why
    trained_on: tuple[str, ...] = ()  # a map world's training maps (their names)
    #: the names evaluations before 2026-12-25 gave its training maps, to today's
    renamed_maps: dict[str, str] = field(default_factory=dict)
    #: the fingerprints of the maps it was evaluated on, by name (several: they differed)
    map_prints: dict[str, set[str]] = field(default_factory=dict)

    def add_map_prints(self, tags: dict[str, str]) -> None:
        """Add the map fingerprints an evaluation run's ``tags`` hold."""
        for name, fingerprint in tagged_fingerprints(tags).items():
            self.map_prints.setdefault(name, set()).add(fingerprint)

    def unseen_maps(self) -> list[str]:
        """The maps it was evaluated on but never trained on (a trained row of a map world:
        the generalization protocol's held-out maps)."""
        if not self.trained_on:
            return []
        return sorted(set(self.maps()) - set(self.trained_on))

    def maps(self) -> list[str]:
        """The maps it was evaluated on, by name (none in a world without maps)."""
        return sorted({Condition(*c).map for c in self.conditions} - {""})

    def by_condition(self) -> dict[Condition, list[SeedResult]]:
        """Its results per :class:`~navbench.evaluation.conditions.Condition` (keys given as
        plain ``(obstacles, fault, p, std)`` tuples, as before navbench 0.3, become ones), with
        the conditions played on several maps pooled over them (:func:`pooled_conditions`)."""
        conds = {Condition(*c): res for c, res in self.conditions.items()}
        return {**conds, **pooled_conditions(conds, self.pooling_key)}

    @property
    def pooling_key(self) -> str:
        """What tells apart the results pooled over maps (:func:`pooled_conditions`): a
        training row's seed runs; a baseline's or outside agent's one result per condition,
        whichever of its evaluation runs gave it (one per map, say)."""
        return "seed" if self.kind in OWN_RUNS else "run_id"


def collect(tracker: Tracker, experiment: str) -> list[ReportRow]:
    """The experiment's training runs and baselines with their evaluation metrics.

    A training run is a row (its seeds' runs hold the metrics). A baseline is deterministic
    given the scenarios, so all evaluation runs of one baseline algorithm form one row: each
    ``navbench evaluate --algo X`` adds its conditions, and a condition evaluated twice keeps
    the newest numbers. An agent navbench did not train (an SB3 model, a ``module:function``)
    is the same: one row per model file or callable."""
    found = tracker.experiment_by_name(experiment)
    if found is None:
        where = mask_uri(tracker.uri)
        meant = did_you_mean(experiment, (e.name for e in tracker.experiments()))
        raise TrackingError(f"--experiment: no experiment {experiment!r} in {where}{meant}")
    runs = tracker.search_runs([found.experiment_id], order_by=["attributes.start_time ASC"])
    rows, owners = _rows_of(runs)
    evaluated: set[str] = set()  # the runs with evaluated seeds (or their own results)
    replaced = {key: Replaced() for key in rows}  # smaller evaluations that replaced larger
    for run in runs:
        kind = run.data.tags.get(KIND_TAG)
        parent = run.data.tags.get("mlflow.parentRunId") if kind == "seed" else run.info.run_id
        if kind not in ("seed", *OWN_RUNS) or parent not in owners:
            continue
        row = rows[owners[parent]]
        seed = run.data.tags.get("seed", "-")
        if kind in OWN_RUNS:
            row.add_map_prints(run.data.tags)
        if EVAL_ENV_TAG in run.data.tags:
            row.worlds.add(read_world_label(run.data.tags[EVAL_ENV_TAG]))
        per_condition = seed_conditions(tracker, run, row)
        if kind == "seed":
            replaced[owners[parent]].seed_run(run)
        for cond, stats in per_condition.items():
            result = SeedResult(run.info.run_id, seed, stats)
            if kind in OWN_RUNS:
                replaced[owners[parent]].own_result(cond, row.conditions.get(cond, []))
                row.conditions[cond] = [result]  # runs come oldest first: the newest stays
            else:
                row.conditions.setdefault(cond, []).append(result)
        if per_condition:
            evaluated.add(parent)
    by_id = {run.info.run_id: run for run in runs}
    _keep_evaluated_runs(rows.values(), evaluated, by_id)
    for row in rows.values():
        if row.kind == "train" and row.run_id in by_id:
            params = by_id[row.run_id].data.params
            row.add_map_prints(by_id[row.run_id].data.tags)
            row.trained_on = training_maps(params)
            row.renamed_maps = legacy_renames(training_entries(params))
            _join_renamed(row)
    for key, row in rows.items():
        conds = {Condition(*c): res for c, res in row.conditions.items()}
        for note in [*replaced[key].notes(conds), *uneven_pools(conds, row.pooling_key)]:
            _note(row, note)
    found_rows = [r for r in rows.values() if r.conditions]
    labelled = distinct_labels(found_rows, {r.run_id: _settings(r, by_id) for r in found_rows})
    return sorted(labelled, key=lambda r: (r.algo, r.label))


def _note(row: ReportRow, note: str) -> None:
    """Add ``note`` to the row's notes once."""
    if note not in row.notes:
        row.notes.append(note)


def training_maps(params: dict[str, str]) -> tuple[str, ...]:
    """The names of the maps a training run's logged ``env.map`` parameter names; none for a
    world without maps."""
    return tuple(map_label(e) for e in training_entries(params))


def training_entries(params: dict[str, str]) -> tuple[str, ...]:
    """The entries of a training run's logged ``env.map`` parameter (one entry, or a list as
    MLflow logs it); none for a world without maps."""
    import ast

    value = params.get("env.map")
    if not value:
        return ()
    entries = ast.literal_eval(value) if value.startswith(("[", "(")) else [value]
    return tuple(str(e) for e in entries)


def _join_renamed(row: ReportRow) -> None:
    """Move the row's results under a legacy map name (:attr:`ReportRow.renamed_maps`) to
    today's, where a seed has none there yet (today's are the newer): one map, one column."""
    moved = set()
    for cond in [c for c in row.conditions if Condition(*c).map in row.renamed_maps]:
        old = Condition(*cond)
        new = old._replace(map=row.renamed_maps[old.map])
        legacy = row.conditions.pop(cond)
        kept = row.conditions.setdefault(new, [])
        kept += [r for r in legacy if r.run_id not in {k.run_id for k in kept}]
        moved.add((old.map, new.map))
    for old_name, new_name in sorted(moved):
        _note(
            row,
            f"results logged as map `{old_name}` before 2026-12-25 are read as {new_name}'s,"
            f" the map.yaml it trained on (an evaluation then on another map.yaml was"
            f" `{old_name}` too: evaluate again to be sure)",
        )


def _rows_of(runs: Sequence[Any]) -> tuple[dict[str, ReportRow], dict[str, str]]:
    """The (still empty) rows of an experiment's runs by row key, and each training or
    evaluation run's row key."""
    rows: dict[str, ReportRow] = {}
    owners: dict[str, str] = {}  # run id -> row key
    training_keys = training_row_keys(runs)
    for run in runs:
        kind = run.data.tags.get(KIND_TAG)
        algo = run.data.tags.get("algo", "?")
        if kind not in ("train", *OWN_RUNS):
            continue
        source = run.data.tags.get(SOURCE_TAG, "")
        world = read_world_label(run.data.tags.get(EVAL_ENV_TAG, ""))  # a row per world
        baseline_key = f"baseline:{algo}:{world}"
        key = {"train": training_keys.get(run.info.run_id, ""), "baseline": baseline_key}
        key = key.get(str(kind)) or f"external:{source}"
        owners[run.info.run_id] = key
        label = run.info.run_name or run.info.run_id
        if kind == "external":
            label = f"{algo} ({Path(source).name})" if source.endswith(".zip") else algo
        variant = run.data.tags.get(VARIANT_TAG, algo)  # runs before navbench 0.2: the algo
        row = rows.setdefault(key, ReportRow(label, algo, run.info.run_id, kind, variant))
        if kind == "train":
            row.run_ids.append(run.info.run_id)
    return rows, owners


def seed_conditions(tracker: Tracker, run: Any, row: ReportRow) -> dict[Condition, dict]:
    """One seed run's statistics per condition, a fault at probability 0 counted as the clean
    condition: where the run holds both (evaluated clean, then again with ``--fault-probs 0,...``),
    the newest evaluation (by the time its episode count was logged) stays and ``row.notes``
    records which one was used."""
    merged: dict[Condition, dict[str, float]] = {}
    written: dict[Condition, Condition] = {}  # the condition as logged, of each kept one
    for cond, stats in sorted(latest_evaluations(run).items()):
        same = cond.normalised()
        if same not in merged:
            merged[same], written[same] = stats, cond
            continue
        previous = (written[same], merged[same])
        if _logged_at(tracker, run, previous[0]) <= _logged_at(tracker, run, cond):
            (older, dropped), (newer, kept) = previous, (cond, stats)
        else:
            (older, dropped), (newer, kept) = (cond, stats), previous
        merged[same], written[same] = kept, newer
        note = (
            f"{same.label}: evaluated as `{older.key}`"
            f" ({int(dropped.get('episodes', 0))} episodes a seed), later as"
            f" `{newer.key}` ({int(kept.get('episodes', 0))} episodes a seed); every table"
            " uses the later evaluation"
        )
        _note(row, note)
    return merged


def latest_evaluations(run: Any) -> dict[Condition, dict[str, float]]:
    """``run``'s evaluation statistics by condition (:func:`evaluation_metrics`) less those
    a newer evaluation of their condition did not log again: an undefined statistic (NaN:
    no success to time, no solvable episode) is not logged, so the value of an earlier
    evaluation would stand beside the newer episode count. An evaluation logs all its
    condition's statistics at one time stamp, so a statistic stamped before its condition's
    ``episodes`` is an earlier evaluation's."""
    per_condition = evaluation_metrics(run.data.metrics)
    if not hasattr(run.data, "to_proto"):  # not MLflow's RunData: values without stamps
        return per_condition
    stamps = {m.key: m.timestamp for m in run.data.to_proto().metrics}
    for cond, stats in per_condition.items():
        episodes = stamps.get(cond.metric("episodes"))
        if episodes is not None:
            for name in [n for n in stats if stamps.get(cond.metric(n), episodes) < episodes]:
                del stats[name]
    return per_condition


def _logged_at(tracker: Tracker, run: Any, cond: Condition) -> int:
    """When ``cond``'s episode count was last logged to ``run`` (ms since the epoch)."""
    history = tracker.metric_history(run.info.run_id, cond.metric("episodes"))
    return max((m.timestamp for m in history), default=0)


def _keep_evaluated_runs(rows: Any, evaluated: set[str], by_id: dict[str, Any]) -> None:
    """Leave out of each row's runs the training runs none of whose seeds was evaluated (a
    stopped run of the same configuration); a row named after such a run takes the name and
    variant of the first run it keeps."""
    for row in rows:
        row.run_ids = [r for r in row.run_ids if r in evaluated]
        if row.run_ids and row.run_id not in row.run_ids:
            row.run_id = row.run_ids[0]
            first = by_id[row.run_id]
            row.label = first.info.run_name or row.run_id
            row.variant = first.data.tags.get(VARIANT_TAG, row.algo)


def _settings(row: ReportRow, by_id: dict[str, Any]) -> dict[str, str]:
    """What tells ``row`` apart from rows of its name: its first run's configuration (no
    seeds, no runtime fields) and the worlds it was evaluated in."""
    run = by_id.get(row.run_id)
    params = run.data.params if run is not None and row.kind == "train" else {}
    kept = {k: v for k, v in params.items() if not k.startswith(NOT_CONFIGURATION)}
    if row.worlds:
        kept["evaluated in"] = ", ".join(sorted(row.worlds))
    return kept


def distinct_labels(
    rows: Sequence[ReportRow], settings: dict[str, dict[str, str]] | None = None
) -> list[ReportRow]:
    """``rows`` with labels made distinct: rows that share a name get the settings in which
    they differ (``settings[run_id]``, e.g. ``dl-ddpg-train (episodes 300)``, at most
    :data:`LABEL_SETTINGS` of them), and where that does not tell them apart (the same
    configuration trained twice), the first 8 characters of their (first) run id."""
    settings = settings or {}
    groups: dict[str, list[ReportRow]] = {}
    for row in rows:
        groups.setdefault(row.label, []).append(row)
    for label, same in groups.items():
        if len(same) < 2:
            continue
        named = {id(row): _differences(row, same, settings) for row in same}
        counts = Counter(named.values())
        for row in same:
            text = named[id(row)]
            told = f" ({text})" if text else ""
            clash = not text or counts[text] > 1
            row.label = f"{label}{told}" + (f" [{row.run_id[:8]}]" if clash else "")
    return list(rows)


def _differences(row: ReportRow, same: Sequence[ReportRow], settings: dict) -> str:
    """The settings of ``row`` that not every row of ``same`` shares, as ``key value``."""
    mine = settings.get(row.run_id, {})
    keys = sorted({k for r in same for k in settings.get(r.run_id, {})})
    differing = [k for k in keys if len({settings.get(r.run_id, {}).get(k) for r in same}) > 1]
    shown = [f"{_short(k)} {mine.get(k, '-')}" for k in differing[:LABEL_SETTINGS]]
    more = len(differing) - LABEL_SETTINGS
    return ", ".join(shown) + (f", +{more} more" if more > 0 else "")


def _short(key: str) -> str:
    """A setting's name in a label: ``train.episodes`` -> ``episodes``, ``env.name`` ->
    ``world``."""
    return "world" if key == "env.name" else key.rpartition(".")[2]
