"""``navbench report``: the paper's Tables 2-4 and a robustness table as Markdown and CSV,
plus the figures (:mod:`navbench.reporting.figures`); the numbers come from
:mod:`navbench.reporting.tables`.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from navbench.atomic import atomic_write_text
from navbench.evaluation.map_identity import differing_maps
from navbench.reporting.figures import trajectory_note, trajectory_row, write_figures
from navbench.reporting.outcomes import RowOutcomes
from navbench.reporting.tables import ReportRow, Table, build_tables, collect, map_places
from navbench.tracking import Tracker, TrackingError

if TYPE_CHECKING:
    from navbench.reporting.comparisons import Comparison

__all__ = [
    "build_tables",
    "collect",
    "to_csv",
    "to_markdown",
    "write_comparisons",
    "write_report",
]


#: The line under a report's title that names its experiment (read back by
#: :func:`reported_experiment`).
EXPERIMENT_LINE = "Experiment: `{}`."


def to_markdown(
    tables: Sequence[Table], rows: Sequence[ReportRow], experiment: str | None = None
) -> str:
    """The report as Markdown: its experiment, one table per paper table, then the run ids."""
    out = ["# navbench report", ""]
    if experiment is not None:
        out += [EXPERIMENT_LINE.format(experiment), ""]
    worlds = sorted({w for row in rows for w in row.worlds})
    if len(worlds) > 1:
        out += [
            "**Rows were evaluated in different worlds** ("
            + "; ".join(f"`{w}`" for w in worlds)
            + "): compare a column only between rows of one world (listed under each run below).",
            "",
        ]
    played = [(r.label, _played_prints(r)) for r in rows]
    out += [f"{line}.\n" for line in differing_maps(played)]
    out += _pooled_maps_note(rows)
    for table in tables:
        out += _table_lines(table)
    notes = [f"- {row.label}: {note}" for row in rows for note in row.notes]
    if notes:
        out += ["## Which evaluation each number uses", "", *notes, ""]
    unseen = [
        f"- {row.label} (trained on {', '.join(row.trained_on)}): {', '.join(row.unseen_maps())}"
        for row in rows
        if row.unseen_maps()
    ]
    if unseen:
        title = "## Maps never trained on (their columns measure generalization)"
        out += [title, "", *unseen, ""]
    out += ["## Runs behind these numbers", "", *(_runs_line(row) for row in rows)]
    return "\n".join(out) + "\n"


def _played_prints(row: ReportRow) -> dict[str, set[str]]:
    """The row's map fingerprints of the maps it has results on (not those it only trained on)."""
    maps = set(row.maps())
    return {name: prints for name, prints in row.map_prints.items() if name in maps}


def _pooled_maps_note(rows: Sequence[ReportRow]) -> list[str]:
    """A paragraph where the rows' "all maps" cells pool different maps (each row pools the
    maps it was evaluated on), naming each row's; else none."""
    from navbench.evaluation.conditions import POOLED

    pooled = {}
    for row in rows:
        conds = row.by_condition()
        if any(c.map == POOLED and c.clean for c in conds):
            pooled[row.label] = sorted({c.map for c in conds if c.clean} - {"", POOLED})
    if len({tuple(maps) for maps in pooled.values()}) < 2:
        return []
    each = "; ".join(f"{label}: {', '.join(maps)}" for label, maps in pooled.items())
    return [
        f'**The rows\' "{POOLED}" cells pool different maps** ({each}): compare them only'
        " between rows of the same maps, or evaluate every row on every map.",
        "",
    ]


def _table_lines(table: Table) -> list[str]:
    """One paper table's Markdown lines: its title, then a line per row (mean, 95 % interval,
    seeds and episodes per column, and the paper's figure beside it where it has one)."""
    out = [f"## {table.title}", ""]
    if table.empty:
        hint = f": `{table.empty_hint}`" if table.empty_hint else ""
        return [*out, f"Nothing evaluated for this table yet{hint}.", ""]
    with_paper = table.shows_paper
    paper = " | paper" if with_paper else ""
    header = ["run"] + [f"{c} (95 % CI; seeds, episodes){paper}" for c in table.columns]
    out.append("| " + " | ".join(header) + " |")
    out.append("|" + "---|" * (1 + (1 + with_paper) * len(table.columns)))
    for label, cells in table.cells.items():
        line = [label]
        for col in table.columns:
            cell = cells.get(col)
            if cell is None:
                line += ["-", "-"] if with_paper else ["-"]
                continue
            digits = 2 if table.unit == "SPL / %" and col.startswith("SPL") else 1
            digits = table.digits.get(col, digits)
            interval = (
                f"[{cell.low:.{digits}f}, {cell.high:.{digits}f}]"
                if cell.low == cell.low
                else "[no interval]"  # one seed of a statistic without its own interval
            )
            line.append(f"{cell.mean:.{digits}f} {interval}; {cell.seeds}, {cell.episodes}")
            if with_paper:
                line.append("-" if cell.paper is None else f"{cell.paper:.1f}")
        out.append("| " + " | ".join(line) + " |")
    return [*out, ""]


def _runs_line(row: ReportRow) -> str:
    """The line under "Runs behind these numbers" naming ``row``'s runs and seeds."""
    seeds = sorted({(s.seed, s.run_id) for res in row.conditions.values() for s in res})
    if row.kind in ("baseline", "external"):  # one row made of several evaluation runs
        listed = "evaluation runs " + ", ".join(f"`{rid}`" for _, rid in seeds)
        what = "baseline" if row.kind == "baseline" else "not trained by navbench"
        return f"- {row.label} ({row.algo}, {what}): {listed}{_worlds(row)}"
    listed = ", ".join(f"seed {seed} `{rid}`" for seed, rid in seeds)
    what = row.algo if row.variant in ("", row.algo) else f"{row.algo} as {row.variant}"
    runs = ", ".join(f"`{rid}`" for rid in row.run_ids or [row.run_id])
    maps = f"; trained on maps: {', '.join(row.trained_on)}" if row.trained_on else ""
    return f"- {row.label} ({what}): {runs}; {listed}{_worlds(row)}{maps}"


def to_csv(tables: Sequence[Table]) -> str:
    """The same numbers as the Markdown, one row per cell."""
    buffer = io.StringIO()
    writer = csv.writer(buffer)
    writer.writerow(
        ["table", "run", "column", "unit", "mean", "low", "high", "seeds", "episodes", "paper"]
    )
    for table in tables:
        for label, cells in table.cells.items():
            for col in table.columns:
                cell = cells.get(col)
                if cell is None:
                    continue
                writer.writerow(
                    [
                        table.key,
                        label,
                        col,
                        table.unit,
                        f"{cell.mean:.4f}",
                        "" if cell.low != cell.low else f"{cell.low:.4f}",  # no interval
                        "" if cell.high != cell.high else f"{cell.high:.4f}",
                        cell.seeds,
                        cell.episodes,
                        "" if cell.paper is None else cell.paper,
                    ]
                )
    return buffer.getvalue()


def write_report(
    tracker: Tracker,
    experiment: str,
    out: Path,
    formats: Sequence[str] = ("md", "csv"),
    fault: str = "runaway",
    figures: bool = True,
    pairs: Sequence[tuple[str, str]] = (),
    trajectory: str | None = None,
) -> list[Path]:
    """Collect, build and write the report (and its figures) into ``out``; with ``pairs``
    (row labels, A against B) also the paired comparisons (:func:`write_comparisons`) and the
    episodes behind them (``outcomes.csv``); the trajectories are the row labelled
    ``trajectory``'s (``ValueError`` before anything is written when no trained row has that
    label), else the best trained row's
    (:func:`~navbench.reporting.figures.trajectory_row`). Returns the files written."""
    rows = collect(tracker, experiment)
    if not rows:
        raise TrackingError(
            f"--experiment: no evaluated runs in {experiment!r}; run navbench evaluate first"
        )
    trajectory_row(rows, trajectory)  # a name that is no trained row's fails here
    tables = build_tables(rows, fault=fault)
    outcomes: list[RowOutcomes] = []
    comparisons: list[Comparison] = []
    if pairs:  # the comparisons are made (and checked) before anything is written
        from navbench.reporting.comparisons import compare_pairs
        from navbench.reporting.outcomes import load_outcomes

        outcomes = load_outcomes(tracker, rows)
        comparisons = compare_pairs(outcomes, pairs, per_task=True)
    if map_places(rows):  # success by detour needs each scenario's shortest path
        from navbench.reporting.detours import detour_table
        from navbench.reporting.outcomes import load_outcomes

        try:
            detours = detour_table(outcomes or load_outcomes(tracker, rows))
        except ValueError:  # episodes that do not line up: the other tables stand without it
            detours = None
        tables += [] if detours is None or detours.empty else [detours]
    files = write_figures(tracker, rows, out, trajectory) if figures else []
    pictures = [f for f in files if f.suffix == ".png"]
    compared = ""
    if pairs:
        from navbench.reporting.outcomes import write_outcomes_csv

        written, compared = write_comparisons(outcomes, comparisons, out, formats, figures)
        files += [write_outcomes_csv(out / "outcomes.csv", outcomes), *written]
    if "md" in formats:
        text = to_markdown(tables, rows, experiment) + ("\n" + compared if compared else "")
        if pictures:
            text += "\n## Figures\n\n"
            if any(p.stem.startswith("trajectory_") for p in pictures):
                text += trajectory_note(rows, trajectory) + "\n"
            text += "".join(f"![{p.stem}]({p.name})\n" for p in pictures)
        files.append(atomic_write_text(out / "report.md", text))
    if "csv" in formats:
        files.append(atomic_write_text(out / "tables.csv", to_csv(tables)))
    return files


def _profile_note(outcomes: Sequence[RowOutcomes]) -> str:
    """A line naming the rows the performance profile leaves out (none: ``""``)."""
    from navbench.reporting.comparison_figures import profile_selection

    cond, drawn, left_out = profile_selection(outcomes)
    if not drawn or not left_out:
        return ""
    return (
        f"\nThe performance profile at {cond[0]} obstacles leaves out {', '.join(left_out)}:"
        f" not evaluated there clean (`navbench evaluate RUN --obstacles {cond[0]}`).\n"
    )


def write_comparisons(
    outcomes: Sequence[RowOutcomes],
    comparisons: Sequence[Comparison],
    out: Path,
    formats: Sequence[str] = ("md", "csv"),
    figures: bool = True,
) -> tuple[list[Path], str]:
    """``comparisons`` (:func:`~navbench.reporting.comparisons.compare_pairs` of ``outcomes``)
    and every row's retention as ``comparisons.md`` / ``.csv`` and ``retention.csv`` and, with
    ``figures``, success versus replay noise and the performance profile at 200 obstacles, into
    ``out``; returns the files and the comparisons' Markdown."""
    from navbench.reporting.comparison_figures import write_comparison_figures
    from navbench.reporting.comparison_tables import comparisons_csv, comparisons_markdown
    from navbench.reporting.retention import retention_csv, retention_markdown, retention_rows

    out.mkdir(parents=True, exist_ok=True)
    files = write_comparison_figures(outcomes, out) if figures else []
    retention = retention_rows(outcomes)
    text = comparisons_markdown(comparisons)
    if files:
        text += "\n### Figures of the comparisons\n\n"
        text += "".join(f"![{p.stem}]({p.name})\n" for p in files)
        text += _profile_note(outcomes)
    if retention:
        text += "\n" + retention_markdown(retention)
    if "md" in formats:
        files.append(atomic_write_text(out / "comparisons.md", "# navbench comparisons\n\n" + text))
    if "csv" in formats:
        files.append(atomic_write_text(out / "comparisons.csv", comparisons_csv(comparisons)))
        if retention:
            files.append(atomic_write_text(out / "retention.csv", retention_csv(retention)))
    return files, text


def newest_experiment(tracker: Tracker) -> str:
    """The experiment of the newest evaluated navbench run in the store (what a bare
    ``navbench report`` covers: what the user just made; a newer training not evaluated yet,
    or a sweep, has nothing to report); ``TrackingError`` when the store holds none."""
    from navbench.evaluation.conditions import parse_metric
    from navbench.tracking import KIND_TAG

    ids = [e.experiment_id for e in tracker.experiments()]
    runs = tracker.search_runs(
        ids, f"tags.`{KIND_TAG}` != 'train'", order_by=["attributes.start_time DESC"]
    )
    for run in runs:  # seeds of trainings, baselines' and outside agents' own runs
        if any(parse_metric(key) is not None for key in run.data.metrics):
            return tracker.experiment_name(run.info.experiment_id)
    raise TrackingError("--experiment: the store holds no evaluated runs yet; evaluate first")


def reported_experiment(folder: Path) -> str | None:
    """The experiment of the report in ``folder`` (None where there is none, or it is older
    than the line naming it)."""
    path = folder / "report.md"
    if not path.is_file():
        return None
    head, tail = EXPERIMENT_LINE.split("{}")
    for line in path.read_text().splitlines()[:5]:
        if line.startswith(head) and line.endswith(tail):
            return line[len(head) : len(line) - len(tail)]
    return None


def _worlds(row: ReportRow) -> str:
    """Where a row was evaluated, for the runs list ("" for runs older than the tag)."""
    return f"; world: {', '.join(f'`{w}`' for w in sorted(row.worlds))}" if row.worlds else ""
