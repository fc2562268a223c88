"""``navbench report``: the paper's tables and figures from MLflow."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from navbench.cli.app import app, bad_input, console

Experiment = Annotated[
    str | None,
    typer.Option(help="MLflow experiment to report on (default: the newest evaluated run's)."),
]
Out = Annotated[Path, typer.Option(help="Folder for the tables and figures.")]
Formats = Annotated[str, typer.Option("--format", help="md, csv or md,csv.")]
Fault = Annotated[str, typer.Option(help="Fault mode of Table 4: runaway (the paper's) or delay.")]
Figures = Annotated[bool, typer.Option(help="Draw the figures too.")]
TrackingUri = Annotated[str | None, typer.Option(help="MLflow tracking URI.")]
Runs = Annotated[Path, typer.Option(help="Folder of the local store.")]
Compare = Annotated[
    list[str] | None,
    typer.Option(
        help="A:B, two row labels: the paired comparison of A against B on the same "
        "scenarios (repeatable); adds comparisons.md/.csv, outcomes.csv and figures."
    ),
]
Outcomes = Annotated[
    list[Path] | None,
    typer.Option(
        help="Compare from this outcomes.csv (a report's) instead of MLflow: only the "
        "comparisons and their figures are written (repeatable: the rows of several reports "
        "together, written to outcomes.csv)."
    ),
]
TrajectoryRow = Annotated[
    str | None,
    typer.Option(
        help="Row label (as the tables print it) of the trained row whose trajectories "
        "trajectory_<n>.png draw; default: the one with the highest success rate without "
        "faults or noise (ties: fewer collisions, then the label)."
    ),
]


@app.command()
def report(
    experiment: Experiment = None,
    out: Out = Path("runs/report"),
    format_: Formats = "md,csv",
    fault: Fault = "runaway",
    figures: Figures = True,
    tracking_uri: TrackingUri = None,
    runs: Runs = Path("runs"),
    compare: Compare = None,
    outcomes: Outcomes = None,
    trajectory_row: TrajectoryRow = None,
) -> None:
    """The paper's Tables 2-4, a robustness table and the figures, from MLflow.

    Markdown and CSV with the paper's numbers beside, from the evaluations logged in MLflow.
    """
    from navbench.atomic import check_writable_folder
    from navbench.reporting.comparisons import compare_pairs, parse_pair
    from navbench.reporting.report import reported_experiment, write_comparisons, write_report

    with bad_input():
        formats = check_options(format_, fault, compare or [], outcomes, trajectory_row)
        check_writable_folder(out, "--out")
        source, labels, experiment = open_source(outcomes, experiment, tracking_uri, runs)
        pairs = [parse_pair(text, labels) for text in compare or []]
        # the comparisons are checked before anything is written: a bad pair leaves no report
        if isinstance(source, list):  # the rows of an outcomes.csv
            comparisons = compare_pairs(source, pairs, per_task=True)
            files, _ = write_comparisons(source, comparisons, out, formats, figures)
            if len(outcomes or []) > 1:  # the rows of several files: one file behind them
                from navbench.reporting.outcomes import write_outcomes_csv

                files.append(write_outcomes_csv(out / "outcomes.csv", source))
        else:
            previous = reported_experiment(out)
            options = {"fault": fault, "figures": figures, "pairs": pairs}
            files = write_report(
                source, experiment, out, formats, **options, trajectory=trajectory_row
            )
            if previous not in (None, experiment):
                console.print(
                    f"[yellow]replaced the report of experiment {previous!r} in {out}[/] "
                    "(--out DIR keeps both)",
                    highlight=False,
                )
    for file in files:
        console.print(f"wrote {file}")


def check_options(
    format_: str, fault: str, compare: list[str], outcomes: list[Path] | None, row: str | None
) -> list[str]:
    """The formats of ``--format`` (``["md", "csv"]``); ``ValueError`` naming the first
    option of ``navbench report`` that is malformed or does not go with the others."""
    formats = [f.strip() for f in format_.split(",") if f.strip()]
    if not formats or set(formats) - {"md", "csv"}:
        raise ValueError(f"--format: expected md, csv or md,csv, got {format_!r}")
    if fault not in ("delay", "runaway"):
        raise ValueError(f"--fault: must be delay or runaway, got {fault!r}")
    for text in compare:
        if ":" not in text.strip(":"):
            raise ValueError(f"--compare: expected A:B (two row labels), got {text!r}")
    if outcomes and not compare:
        raise ValueError("--outcomes: give the pairs to compare with --compare A:B")
    if outcomes and row is not None:
        raise ValueError(
            "--trajectory-row: the trajectories are drawn from MLflow, not from --outcomes"
        )
    return formats


def open_source(
    outcomes: list[Path] | None, experiment: str | None, tracking_uri: str | None, runs: Path
) -> tuple[Any, list[str], str]:
    """What the report is made from, its row labels and its experiment: the rows of the
    ``outcomes`` files (a list) when given, else the tracking store holding ``experiment``
    (None: the newest run's, said on the console); ``ValueError`` naming the option when it is
    not there."""
    from navbench.reporting.report import collect, newest_experiment
    from navbench.tracking import Tracker

    if outcomes:
        from navbench.reporting.outcomes import read_outcomes_files

        rows = read_outcomes_files(outcomes)
        return rows, [row.label for row in rows], experiment or ""
    tracker = Tracker.connect(tracking_uri, runs, create=False)
    if experiment is None:
        experiment = newest_experiment(tracker)
        others = sorted(
            e.name for e in tracker.experiments() if e.name not in (experiment, "Default")
        )
        more = f"; also here: {', '.join(others)}" if others else ""
        console.print(
            f"report on experiment {experiment!r} (the newest evaluation's; --experiment NAME for "
            f"another{more})",
            highlight=False,
        )
    found = collect(tracker, experiment)
    if not found:
        raise ValueError(
            f"--experiment: no evaluated runs in {experiment!r}; run navbench evaluate first"
        )
    return tracker, [row.label for row in found], experiment
