"""The report's cells and tables, from the rows of :mod:`navbench.reporting.rows`.

A cell is the mean over seeds with a 95 % interval: a two-level bootstrap across seeds (seeds
resampled, then each resampled seed's episodes resampled from its own success count) when
there are several seeds, the Wilson interval of the single seed otherwise. The number of seeds
and episodes behind each cell and the paper's number stand beside it.
"""

from __future__ import annotations

import csv
import io
import re
import zlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from importlib import resources

import numpy as np

from navbench.evaluation.conditions import POOLED, Condition, place_name, place_order
from navbench.evaluation.stats import wilson_interval
from navbench.reporting.row_keys import NOT_CONFIGURATION, training_row_keys  # noqa: F401 (0.2's home)
from navbench.reporting.rows import (  # noqa: F401 (their home before navbench 0.3)
    OWN_RUNS,
    ReportRow,
    SeedResult,
    collect,
    distinct_labels,
)

#: A report's condition (obstacles, fault, fault probability, sensor-noise std): the
#: :class:`~navbench.evaluation.conditions.Condition` named tuple (this name is navbench 0.2's).
ConditionKey = Condition
PAPER_ROWS = {"dl-ddpg": "DL-DDPG", "ddpg": "DDPG", "td3": "TD3"}
BOOTSTRAP = 2000


@dataclass(frozen=True)
class Cell:
    """A table cell: mean over seeds with its 95 % interval (NaN bounds: none, as for one seed
    of a statistic without an interval of its own) and what stands behind it."""

    mean: float
    low: float
    high: float
    seeds: int
    episodes: int
    paper: float | None = None


def paper_row(row: ReportRow) -> str:
    """The paper's row for a report row: its variant's (``dl-ddpg`` at any replay noise is
    DL-DDPG; ``dl-td3`` is none of the paper's), "" if none."""
    variant = re.sub(r"-noise[0-9.e+-]+$", "", row.variant or row.algo)
    return PAPER_ROWS.get(variant, "")


def results_rng(results: Sequence[SeedResult], seed: int = 0) -> np.random.Generator:
    """The bootstrap generator of one cell, derived from the numbers behind it: the same
    results get the same interval in every table and whatever else the report holds."""
    key = "|".join(
        f"{r.run_id}:{r.stats.get('success_rate')}:{r.stats.get('episodes')}" for r in results
    )
    return np.random.default_rng([seed, zlib.crc32(key.encode())])


def success_cell(results: Sequence[SeedResult], rng: np.random.Generator) -> Cell:
    """Success rate (%) over seeds: two-level bootstrap across seeds, Wilson for one seed;
    where the bootstrap degenerates to a point (every seed at 0 % or every seed at 100 %), the
    Wilson interval of all the episodes pooled (a binomial bound, never a zero-width one)."""
    rates = np.array([r.stats["success_rate"] for r in results])
    counts = np.array([int(r.stats["episodes"]) for r in results])
    wins = np.round(rates * counts).astype(int)
    mean = float(rates.mean())
    if len(results) == 1:
        low, high = wilson_interval(int(wins[0]), int(counts[0]))
    else:
        picks = rng.integers(0, len(results), size=(BOOTSTRAP, len(results)))
        resampled = rng.binomial(counts[picks], rates[picks]) / counts[picks]
        low, high = np.quantile(resampled.mean(axis=1), [0.025, 0.975])
        if low == high:
            low, high = wilson_interval(int(wins.sum()), int(counts.sum()))
    return Cell(100 * mean, 100 * float(low), 100 * float(high), len(results), int(counts.sum()))


def time_cell(results: Sequence[SeedResult], rng: np.random.Generator) -> Cell | None:
    """Mean completion time (s) of successful episodes over seeds: bootstrap across seeds,
    the seed's own interval for one seed."""
    timed = [r for r in results if "mean_time_s" in r.stats]
    if not timed:
        return None
    means = np.array([r.stats["mean_time_s"] for r in timed])
    episodes = int(sum(r.stats["episodes"] for r in timed))
    if len(timed) == 1:
        low = timed[0].stats.get("time_low_s", means[0])
        high = timed[0].stats.get("time_high_s", means[0])
    else:
        picks = rng.integers(0, len(timed), size=(BOOTSTRAP, len(timed)))
        low, high = np.quantile(means[picks].mean(axis=1), [0.025, 0.975])
    return Cell(float(means.mean()), float(low), float(high), len(timed), episodes)


def paper_table(name: str) -> dict[str, dict[str, float]]:
    """A table of the paper (shipped with navbench): ``{algorithm: {column: value}}``."""
    text = (resources.files("navbench") / "data" / "paper" / name).read_text()
    out: dict[str, dict[str, float]] = {}
    for row in csv.DictReader(io.StringIO(text)):
        algorithm = row.pop("algorithm")
        out[algorithm] = {k: float(v) for k, v in row.items()}
    return out


@dataclass
class Table:
    """A report table: row labels x column labels of cells (None where nothing was measured)."""

    key: str
    title: str
    unit: str
    columns: list[str]
    cells: dict[str, dict[str, Cell | None]]
    empty_hint: str = ""  # what to run when nothing was evaluated for this table
    with_paper: bool = True  # whether the paper's number stands beside each cell
    digits: dict[str, int] = field(default_factory=dict)  # decimals per column (default: 1)

    @property
    def empty(self) -> bool:
        """Whether no cell holds a number."""
        return not any(c is not None for cells in self.cells.values() for c in cells.values())

    @property
    def shows_paper(self) -> bool:
        """Whether the Markdown has a paper column beside each of ours: where the paper has
        a number for some cell (not in a map world's tables, say, nor beside delay faults)."""
        cells = (c for cells in self.cells.values() for c in cells.values() if c is not None)
        return self.with_paper and any(c.paper is not None for c in cells)


def build_tables(rows: Sequence[ReportRow], fault: str = "runaway", seed: int = 0) -> list[Table]:
    """Table 2 (success, 100/150/200 obstacles), Table 3 (completion time), Table 4 (success at
    150 obstacles per ``fault`` probability), robustness (success at 150 vs sensor noise) and
    SPL with the failures (collisions, time-outs) per obstacle count, then the navigation
    metrics per clean obstacle count (:mod:`navbench.reporting.navigation`)."""
    from navbench.reporting.failures import failures_table
    from navbench.reporting.navigation import navigation_tables

    t2, t3 = clean_tables(rows, seed)
    places: list[int | str | None] = [*map_places(rows)] or [None]  # None: the stress count
    stressed = [fault_table(rows, fault, seed, p) for p in places]
    stressed += [noise_table(rows, seed, p) for p in places]
    return [t2, t3, *stressed, failures_table(rows, seed), *navigation_tables(rows, seed)]


def map_places(rows: Sequence[ReportRow]) -> list[str]:
    """The maps the rows were evaluated on, by name, and the pooled place where there are
    several (a map world: one fault and one noise table each); none in a world without maps."""
    places = {c.place for r in rows for c in r.by_condition() if c.map}
    return sorted(places, key=place_order)  # type: ignore[arg-type]


def clean_tables(rows: Sequence[ReportRow], seed: int = 0) -> tuple[Table, Table]:
    """Tables 2 and 3: success (%) and completion time (s) without faults or noise, at the
    paper's 100 / 150 / 200 obstacles plus whatever else was evaluated."""
    paper2 = paper_table("table2_success.csv")
    paper3 = paper_table("table3_completion_time_s.csv")
    measured = {c.place for r in rows for c in r.by_condition() if c.clean}
    paper_counts = {100, 150, 200}
    counts = sorted(
        measured | paper_counts if measured & paper_counts else measured, key=place_order
    )
    counts = counts or [100, 150, 200]
    columns = [place_name(n) for n in counts]
    hint = "navbench evaluate RUN"  # the run's own eval: section has its room's counts
    title2 = "Table 2: success rate (%) without faults or noise"
    t2 = Table("table2_success", title2, "%", columns, {}, hint)
    title3 = "Table 3: mean completion time (s) of successful episodes"
    t3 = Table("table3_completion_time", title3, "s", columns, {}, hint)
    for row in rows:
        paper_name = paper_row(row)
        clean = {c.place: res for c, res in row.by_condition().items() if c.clean}
        t2.cells[row.label], t3.cells[row.label] = {}, {}
        for n, col in zip(counts, columns, strict=True):
            res = clean.get(n)
            p2 = paper2.get(paper_name, {}).get(f"obstacles_{n}")
            p3 = paper3.get(paper_name, {}).get(f"obstacles_{n}")
            success = success_cell(res, results_rng(res, seed)) if res else None
            t2.cells[row.label][col] = _with_paper(success, p2) if success else None
            cell = time_cell(res, results_rng(res, seed)) if res else None
            t3.cells[row.label][col] = _with_paper(cell, p3) if cell else None
    return t2, t3


def stress_count(rows: Sequence[ReportRow], stressed: Callable[[Condition], bool]) -> int:
    """The obstacle count of the fault and noise tables: the paper's 150 where anything was
    evaluated there under stress, else the count most evaluated under stress (a small room's);
    with nothing under stress, 150, or the largest count evaluated clean where every one is
    below 150 (a small room's, so the empty table's hint is a command that runs there)."""
    counts = [c.obstacles for r in rows for c in r.by_condition() if stressed(c) and not c.map]
    if 150 in counts:
        return 150
    if counts:
        return max(set(counts), key=counts.count)
    clean = {c.obstacles for r in rows for c in r.by_condition() if c.clean and not c.map}
    return 150 if not clean or max(clean) >= 150 else max(clean)


def fault_table(
    rows: Sequence[ReportRow], fault: str, seed: int = 0, place: int | str | None = None
) -> Table:
    """Table 4: success (%) per probability of ``fault`` (p = 0 is the clean condition) at
    ``place`` (a map; None: :func:`stress_count` obstacles); for ``runaway`` the paper's
    columns are paired with ours in increasing order where ours start at p = 0 (the paper's
    first column is its Table 2's: p = 0; its others' probabilities are not known), for
    ``delay`` no paper number stands beside them (the paper's faults are runaway ones, at 150
    obstacles)."""
    n = place
    if n is None:
        n = stress_count(
            rows, lambda c: c.fault == fault and c.fault_prob > 0 and not c.sensor_noise
        )
    paper4 = paper_table("table4_runaway_success.csv") if fault == "runaway" and n == 150 else {}

    def matches(c: Condition, p: float) -> bool:
        at_p = c.fault_prob == p and (c.fault == fault or p == 0.0)
        return c.place == n and c.sensor_noise == 0.0 and at_p

    probs = sorted(
        {c.fault_prob for r in rows for c in r.by_condition() if matches(c, c.fault_prob)}
    )
    if probs == [0.0]:
        probs = []  # the clean column alone is Table 2's, not a fault table
    title = (
        f"Table 4: success rate (%) at {place_name(n)} under '{fault}' faults "
        "(per-step probability)"
    )
    hint = f"navbench evaluate RUN {_where(n)} --fault {fault} --fault-probs 0,0.05,0.1,0.2"
    name = "table4_fault_success" + (f"_{n}" if isinstance(n, str) else "")
    table = Table(name, title, "%", [f"p = {p:g}" for p in probs], {}, hint)
    anchored = bool(probs) and probs[0] == 0.0  # the paper's first column is its clean one
    for row in rows:
        paper_name = paper_row(row)
        table.cells[row.label] = {}
        for i, p in enumerate(probs):
            res = next((r for c, r in row.by_condition().items() if matches(c, p)), None)
            p4 = paper4.get(paper_name, {}).get(f"runaway_p{i + 1}") if anchored else None
            cell = _with_paper(success_cell(res, results_rng(res, seed)), p4) if res else None
            table.cells[row.label][f"p = {p:g}"] = cell
    return table


def noise_table(rows: Sequence[ReportRow], seed: int = 0, place: int | str | None = None) -> Table:
    """Robustness: success (%) versus sensor-noise std (no faults) at ``place`` (a map; None:
    :func:`stress_count` obstacles)."""
    n = place
    if n is None:
        n = stress_count(rows, lambda c: c.sensor_noise > 0 and c.fault_prob == 0.0)

    def matches(c: Condition, s: float) -> bool:
        return c.place == n and c.fault_prob == 0.0 and c.sensor_noise == s

    noises = sorted(
        {c.sensor_noise for r in rows for c in r.by_condition() if matches(c, c.sensor_noise)}
    )
    if noises == [0.0]:
        noises = []  # the clean column alone is Table 2's
    title = f"Robustness: success rate (%) at {place_name(n)} versus sensor-noise std"
    hint = f"navbench evaluate RUN {_where(n)} --sensor-noise 0,0.05,0.1"
    name = "robustness_sensor_noise" + (f"_{n}" if isinstance(n, str) else "")
    table = Table(name, title, "%", [f"std {s:g}" for s in noises], {}, hint)
    for row in rows:
        table.cells[row.label] = {}
        for s in noises:
            res = next((r for c, r in row.by_condition().items() if matches(c, s)), None)
            table.cells[row.label][f"std {s:g}"] = (
                success_cell(res, results_rng(res, seed)) if res else None
            )
    return table


def _where(place: int | str) -> str:
    """The option of ``navbench evaluate`` that plays ``place``: an obstacle count or a map."""
    if place == POOLED:
        return "--maps MAP,MAP"
    return f"--maps {place}" if isinstance(place, str) else f"--obstacles {place}"


def _with_paper(cell: Cell, paper: float | None) -> Cell:
    return Cell(cell.mean, cell.low, cell.high, cell.seeds, cell.episodes, paper)
