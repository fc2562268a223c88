"""``navbench report``: the paper's tables and figures from MLflow."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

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
) -> None:
    """The paper's Tables 2-4, a robustness table and the figures, from MLflow.

    Markdown and CSV with the paper's numbers beside, from the evaluations logged in MLflow.
    """
    from navbench.reporting.report import write_report
    from navbench.tracking import Tracker

    formats = [f.strip() for f in format_.split(",") if f.strip()]
    with bad_input():
        if not formats or set(formats) - {"md", "csv"}:
            raise ValueError(f"--format: expected md, csv or md,csv, got {format_!r}")
        if fault not in ("delay", "runaway"):
            raise ValueError(f"--fault: must be delay or runaway, got {fault!r}")
        tracker = Tracker.connect(tracking_uri, runs, create=False)
        from navbench.reporting.report import collect

        if not collect(tracker, experiment):
            raise ValueError(
                f"--experiment: no evaluated runs in {experiment!r}; run navbench evaluate first"
            )
    files = write_report(tracker, experiment, out, formats, fault=fault, figures=figures)
    for file in files:
        console.print(f"wrote {file}")
