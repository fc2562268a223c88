"""``navbench report``: the paper's tables and figures from MLflow."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from navbench.cli.app import app, bad_input, console


@app.command()
def report(
    experiment: Annotated[str, typer.Option(help="MLflow experiment to report on.")] = "navbench",
    out: Annotated[Path, typer.Option(help="Folder for the tables and figures.")] = Path(
        "runs/report"
    ),
    format_: Annotated[str, typer.Option("--format", help="md, csv or md,csv.")] = "md,csv",
    fault: Annotated[
        str, typer.Option(help="Fault mode of Table 4: runaway (the paper's) or delay.")
    ] = "runaway",
    figures: Annotated[bool, typer.Option(help="Draw the figures too.")] = True,
    tracking_uri: Annotated[str | None, typer.Option(help="MLflow tracking URI.")] = None,
    runs: Annotated[Path, typer.Option(help="Folder of the local store.")] = Path("runs"),
    compare: Annotated[
        list[str] | None,
        typer.Option(
            help="A:B, two row labels: the paired comparison of A against B on the same "
            "scenarios (repeatable); adds comparisons.md/.csv, outcomes.csv and figures."
        ),
    ] = None,
    outcomes: Annotated[
        Path | None,
        typer.Option(
            help="Compare from this outcomes.csv (a report's) instead of MLflow: only the "
            "comparisons and their figures are written."
        ),
    ] = None,
) -> None:
    """The paper's Tables 2-4, a robustness table and the figures, from MLflow.

    Markdown and CSV with the paper's numbers beside, from the evaluations logged in MLflow.
    """
    from navbench.reporting.report import write_comparisons, write_report

    formats = [f.strip() for f in format_.split(",") if f.strip()]
    with bad_input():
        if not formats or set(formats) - {"md", "csv"}:
            raise ValueError(f"--format: expected md, csv or md,csv, got {format_!r}")
        if fault not in ("delay", "runaway"):
            raise ValueError(f"--fault: must be delay or runaway, got {fault!r}")
        pairs = [parse_pair(text) for text in compare or []]
        source = open_source(pairs, outcomes, experiment, tracking_uri, runs)
    if isinstance(source, list):  # the rows of an outcomes.csv
        files, _ = write_comparisons(source, pairs, out, formats, figures)
    else:
        files = write_report(
            source, experiment, out, formats, fault=fault, figures=figures, pairs=pairs
        )
    for file in files:
        console.print(f"wrote {file}")


def open_source(
    pairs: list[tuple[str, str]],
    outcomes: Path | None,
    experiment: str,
    tracking_uri: str | None,
    runs: Path,
) -> Any:
    """What the report is made from: the rows of ``outcomes`` (a list) when given, else the
    tracking store holding ``experiment``; ``ValueError`` naming the option when it is not
    there or a compared label is not one of its rows."""
    from navbench.reporting.report import collect
    from navbench.tracking import Tracker

    if outcomes is not None:
        from navbench.reporting.outcomes import read_outcomes_csv

        if not pairs:
            raise ValueError("--outcomes: give the pairs to compare with --compare A:B")
        if not outcomes.is_file():
            raise ValueError(f"--outcomes: no file {outcomes} (a report's outcomes.csv)")
        rows = read_outcomes_csv(outcomes)
        check_labels(pairs, [row.label for row in rows])
        return rows
    tracker = Tracker.connect(tracking_uri, runs, create=False)
    found = collect(tracker, experiment)
    if not found:
        raise ValueError(
            f"--experiment: no evaluated runs in {experiment!r}; run navbench evaluate first"
        )
    check_labels(pairs, [row.label for row in found])
    return tracker


def parse_pair(text: str) -> tuple[str, str]:
    """``A:B`` as the pair (A, B); ``ValueError`` naming ``--compare`` otherwise."""
    left, sep, right = text.partition(":")
    if not sep or not left.strip() or not right.strip() or ":" in right:
        raise ValueError(f"--compare: expected A:B (two row labels), got {text!r}")
    return left.strip(), right.strip()


def check_labels(pairs: list[tuple[str, str]], labels: list[str]) -> None:
    """``ValueError`` naming ``--compare`` and the rows there are, for a label not among
    ``labels``."""
    for label in (name for pair in pairs for name in pair):
        if label not in labels:
            known = ", ".join(sorted(labels))
            raise ValueError(f"--compare: no report row {label!r} (rows: {known})")
