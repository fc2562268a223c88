"""Per-episode outcomes of report rows: for each seed and condition, what happened on each
held-out scenario (success, collision or time-out), in scenario order.

Paired comparisons need these, not the per-seed rates of the tables: two rows are compared on
the same scenarios. They come from the ``episodes.csv`` files that ``navbench evaluate`` (and a
campaign's evaluations) log to a training run's artifacts (``evaluation/<UTC time>/``; a
condition evaluated twice keeps the newest), and they are written to and read back from one
compact CSV (:func:`write_outcomes_csv`: a row per seed and condition, the outcomes as one
string of ``S`` / ``C`` / ``T``), small enough to commit beside a report.
"""

from __future__ import annotations

import csv
import io
import tempfile
import zlib
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from navbench.agents.registry import NOISE_FIELD, NOISE_KIND_TAG
from navbench.atomic import atomic_write_text
from navbench.evaluation.conditions import Condition
from navbench.reporting.row_keys import NOT_CONFIGURATION
from navbench.reporting.tables import ReportRow
from navbench.tracking import Tracker

#: Outcome codes, one character per episode.
SUCCESS, COLLISION, TIMEOUT = "S", "C", "T"
#: Parameters that name the algorithm or its replay noise (what a noise curve varies; what the
#: noise perturbs is the row's ``replay_noise_kind``).
_ALGORITHM = ("algo.name", "algo.noise_std", "algo.noise_target", "algo.noise_clipped")
_COLUMNS = [
    "row",
    "algo",
    "variant",
    "replay_noise",
    "setup",
    "seed",
    "obstacles",
    "fault",
    "fault_prob",
    "sensor_noise",
    "first_scenario",
    "episodes",
    "outcomes",
]


@dataclass
class RowOutcomes:
    """One report row's episodes: ``conditions[cond][seed]`` is a string of outcome codes, one
    per scenario from ``first[cond]`` on (scenario seeds ``first, first + 1, ...``)."""

    label: str
    algo: str
    variant: str
    replay_noise: float  # std of the replay noise (0: none)
    setup: str  # the training configuration apart from the algorithm and its replay noise
    conditions: dict[Condition, dict[str, str]] = field(default_factory=dict)
    first: dict[Condition, int] = field(default_factory=dict)
    #: each scenario's shortest path over its straight start-goal line, per condition, where
    #: the episodes say (a static map's; from MLflow only, not kept in outcomes.csv)
    detours: dict[Condition, np.ndarray] = field(default_factory=dict, compare=False)
    #: what the replay noise perturbs when not every component unclipped, e.g.
    #: ``rays-clipped`` (:func:`~navbench.agents.registry.noise_kind`); "" otherwise
    replay_noise_kind: str = ""

    def success(self, cond: Condition, seeds: Sequence[str] | None = None) -> np.ndarray:
        """Successes of ``cond`` as a (seeds, scenarios) array of 0.0 / 1.0: of ``seeds`` in
        that order, or of every seed in seed order."""
        by_seed = self.conditions[cond]
        chosen = sorted(by_seed, key=_seed_order) if seeds is None else seeds
        return np.array([[c == SUCCESS for c in by_seed[s]] for s in chosen], dtype=float)

    def add(self, cond: Condition, seed: str, codes: str, first: int) -> None:
        """Record a seed's outcomes in ``cond`` from scenario ``first`` on (replacing an older
        evaluation of that seed); ``ValueError`` when its other seeds played other scenarios.
        A fault at probability 0 is the clean condition."""
        cond = Condition(*cond).normalised()  # a plain tuple from navbench 0.2 code too
        others = set(self.conditions.get(cond, {})) - {seed}
        if others and self.first[cond] != first:
            raise ValueError(
                f"{self.label}: seed {seed} played scenarios from {first} in {cond.key}, "
                f"its other seeds from {self.first[cond]}"
            )
        self.conditions.setdefault(cond, {})[seed] = codes
        self.first[cond] = first

    def played(self, cond: Condition) -> int:
        """The scenarios every seed played in ``cond``; 0 when its seeds played different
        numbers of them."""
        lengths = {len(codes) for codes in self.conditions[cond].values()}
        return lengths.pop() if len(lengths) == 1 else 0

    def seeds(self, conds: Sequence[Condition]) -> list[str]:
        """The seeds evaluated in every one of ``conds``, in seed order."""
        common = set.intersection(*(set(self.conditions[c]) for c in conds))
        return sorted(common, key=_seed_order)

    @property
    def base(self) -> str:
        """The algorithm without replay noise (``dl-td3`` -> ``td3``)."""
        return self.algo.removeprefix("dl-")


def load_outcomes(tracker: Tracker, rows: Sequence[ReportRow]) -> list[RowOutcomes]:
    """The episodes behind each row, from the evaluation artifacts of its training runs (or of
    a baseline's evaluation runs); rows with none are left out."""
    found = []
    for row in rows:
        # a baseline's evaluation runs, oldest first: the newest evaluation of a condition stays
        runs = row.run_ids or sorted(
            {s.run_id for res in row.conditions.values() for s in res},
            key=lambda run_id: tracker.get_run(run_id).info.start_time,
        )
        first = tracker.get_run(runs[0]).data
        params = first.params if row.kind == "train" else {}
        noise = float(first.tags.get(NOISE_FIELD, 0)) if row.kind == "train" else 0.0
        out = RowOutcomes(row.label, row.algo, row.variant or row.algo, noise, _setup(params))
        out.replay_noise_kind = first.tags.get(NOISE_KIND_TAG, "") if noise > 0 else ""
        for run_id in runs:
            _add_run(tracker, run_id, out, row.renamed_maps)
        if out.conditions:
            found.append(out)
    return found


def _add_run(
    tracker: Tracker, run_id: str, out: RowOutcomes, renamed: dict[str, str] | None = None
) -> None:
    """Add the episodes of each of ``run_id``'s evaluations to ``out`` (the newest of a
    condition stays), a map under a legacy name (``renamed``: to today's) under today's."""
    import pandas as pd

    folders = sorted(
        a.path for a in tracker.list_artifacts(run_id, "evaluation") if a.is_dir
    )  # UTC times: oldest first, so the newest evaluation of a condition stays
    for folder in folders:
        names = {Path(a.path).name for a in tracker.list_artifacts(run_id, folder)}
        if "episodes.csv" not in names:  # an evaluation folder of an older navbench
            continue
        with tempfile.TemporaryDirectory() as tmp:
            path = tracker.download(run_id, f"{folder}/episodes.csv", Path(tmp))
            frame = pd.read_csv(path, dtype={"seed": str})
        frame["seed"] = frame["seed"].fillna("-")
        if "map" not in frame.columns:  # a world without maps (and every navbench before 0.4)
            frame["map"] = ""
        frame["map"] = frame["map"].fillna("").astype(str).replace(renamed or {})
        keys = ["seed", "obstacles", "fault", "fault_prob", "sensor_noise", "map"]
        for (seed, obstacles, fault, prob, noise, where), group in frame.groupby(keys, sort=False):
            group = group.sort_values("scenario_seed")
            cond = Condition(int(obstacles), str(fault), float(prob), float(noise), str(where))
            codes = np.where(
                group["success"].astype(bool),
                SUCCESS,
                np.where(group["collision"].astype(bool), COLLISION, TIMEOUT),
            )
            scenarios = group["scenario_seed"].to_numpy(dtype=np.int64)
            if np.any(np.diff(scenarios) != 1):
                raise ValueError(f"{folder}: scenario seeds of {cond.key} are not consecutive")
            out.add(cond, str(seed), "".join(codes), int(scenarios[0]))
            if "shortest_path_m" in group.columns:
                straight = group["start_goal_distance_m"].to_numpy(dtype=float)
                out.detours[cond.normalised()] = group["shortest_path_m"].to_numpy(float) / straight


def write_outcomes_csv(path: Path, rows: Sequence[RowOutcomes]) -> Path:
    """Write every row's outcomes to one CSV (atomically); returns the path."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    maps = any(Condition(*cond).map for row in rows for cond in row.conditions)
    kinds = any(row.replay_noise_kind for row in rows)
    # a column of what replay noise perturbs only where a row says, a map column where maps are
    columns = [*_COLUMNS, *(["replay_noise_kind"] if kinds else []), *(["map"] if maps else [])]
    writer.writerow(columns)
    for row in rows:
        for cond in sorted(row.conditions):
            for seed in sorted(row.conditions[cond], key=_seed_order):
                codes = row.conditions[cond][seed]
                obstacles, fault, prob, noise = cond[:4]
                named = [row.label, row.algo, row.variant, f"{row.replay_noise:g}", row.setup]
                where = [obstacles, fault, f"{prob:g}", f"{noise:g}", row.first[cond]]
                line = [*named, seed, *where, len(codes), codes]
                line += [row.replay_noise_kind] if kinds else []
                writer.writerow([*line, Condition(*cond).map] if maps else line)
    return atomic_write_text(path, buffer.getvalue())


def read_outcomes_csv(path: Path) -> list[RowOutcomes]:
    """The rows of a CSV written by :func:`write_outcomes_csv`; ``ValueError`` naming the file
    and line when a row is malformed."""
    rows: dict[str, RowOutcomes] = {}
    with open(path, newline="") as handle:
        reader = csv.DictReader(handle)
        missing = [name for name in _COLUMNS if name not in (reader.fieldnames or [])]
        if missing:
            raise ValueError(f"{path}: not an outcomes.csv (no column {', '.join(missing)})")
        for line, record in enumerate(reader, start=2):
            try:
                codes = record["outcomes"]
                if len(codes) != int(record["episodes"]) or set(codes) - {
                    SUCCESS,
                    COLLISION,
                    TIMEOUT,
                }:
                    raise ValueError("outcomes do not match episodes")
                cond = Condition(
                    int(record["obstacles"]),
                    record["fault"],
                    float(record["fault_prob"]),
                    float(record["sensor_noise"]),
                    record.get("map") or "",
                )
                row = rows.setdefault(
                    record["row"],
                    RowOutcomes(
                        record["row"],
                        record["algo"],
                        record["variant"],
                        float(record["replay_noise"]),
                        record["setup"],
                        replay_noise_kind=record.get("replay_noise_kind") or "",
                    ),
                )
                row.add(cond, record["seed"], codes, int(record["first_scenario"]))
            except (KeyError, TypeError, ValueError) as error:
                raise ValueError(f"{path}:{line}: {error}") from None
    return list(rows.values())


def read_outcomes_files(paths: Sequence[Path]) -> list[RowOutcomes]:
    """The rows of several outcomes CSVs together (reports of other experiments or stores);
    ``ValueError`` naming ``--outcomes`` and the files when one is missing or two hold a row of
    the same label."""
    rows: list[RowOutcomes] = []
    found: dict[str, Path] = {}
    for path in paths:
        if not path.is_file():
            raise ValueError(f"--outcomes: no file {path} (a report's outcomes.csv)")
        for row in read_outcomes_csv(path):
            if row.label in found:
                raise ValueError(
                    f"--outcomes: row {row.label!r} is in {found[row.label]} and in {path}; "
                    "give each row once"
                )
            found[row.label] = path
            rows.append(row)
    return rows


def _setup(params: dict[str, Any]) -> str:
    """A short key of the training configuration apart from the algorithm and its replay
    noise (runs of one setup make one noise curve); "" for baselines."""
    if not params:
        return ""
    kept = sorted(
        (k, v)
        for k, v in params.items()
        if not k.startswith(NOT_CONFIGURATION) and k not in _ALGORITHM
    )
    return f"{zlib.crc32(repr(kept).encode()):08x}"


def _seed_order(seed: str) -> tuple[int, str]:
    return (int(seed), "") if seed.isdigit() else (1 << 30, seed)
