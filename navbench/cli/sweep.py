"""``navbench sweep``: an optuna study over a run spec."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from navbench.cli.app import INTERRUPTED, app, bad_input, console, errors, fail
from navbench.cli.app import OLD_OUT as OLD


def _print_study(result: Any, out: Path, storage: str) -> None:
    """Print what the sweep left: the study's finished trials, the files written under
    ``out``, a note on tied best trials, and the dashboard command for ``storage``."""
    from navbench.redaction import mask_uri
    from navbench.tuning.results import tie_note
    from navbench.tuning.sweep import finished_trials

    name = result.study_name
    console.print(
        f"study {name}: {finished_trials(result)} finished trials ({len(result.trials)} in all)"
    )
    for file in sorted((out / "sweeps" / name).glob("*")):
        console.print(f"wrote {file}")
    tie = tie_note(result)
    if tie:
        console.print(f"[yellow]{tie}[/]", highlight=False)
    console.print(f"dashboard: optuna-dashboard {mask_uri(storage)}")


def _say_waiting(error: BaseException) -> None:
    from navbench.tuning.storage import RETRY_S, first_line

    errors.print(
        f"[yellow]waiting:[/] the study database does not answer ({first_line(error)}); "
        f"trying again for up to {RETRY_S:.0f} s (Ctrl-C stops)",
        highlight=False,
    )


def _check_stores(out: Path, tracking_uri: str | None, storage: str | None) -> None:
    """``ValueError`` or ``TrackingError`` (one line) unless the sweep can use its stores: the
    MLflow one (``MLFLOW_TRACKING_URI`` too) answers and its folder, as ``--runs``, can be
    written; the study's ``--storage`` can be used (the default's folder is ``--runs``)."""
    from navbench.atomic import check_writable_folder
    from navbench.tracking import check_reachable, default_tracking_uri, sqlite_path
    from navbench.tuning.storage import check_storage
    from navbench.tuning.sweep import default_storage

    uri = tracking_uri or default_tracking_uri(out)
    check_reachable(uri)
    check_writable_folder(out, "--runs")
    store = sqlite_path(uri)
    if store is not None and store.parent != out.resolve():
        check_writable_folder(store.parent, "tracking.tracking_uri")
    check_storage(storage or default_storage(out), _say_waiting, folder_made=not storage)


@app.command()
def sweep(
    sweep_file: Annotated[Path, typer.Argument(help="Sweep file (base spec, space, budget).")],
    trials: Annotated[int, typer.Option(min=1, help="Finished trials the study should hold.")] = 20,
    workers: Annotated[int, typer.Option(min=1, help="Worker processes on this machine.")] = 1,
    storage: Annotated[
        str | None, typer.Option(help="optuna storage URL (default: sqlite under --out).")
    ] = None,
    study: Annotated[str | None, typer.Option(help="Study name (overrides the file's).")] = None,
    episodes: Annotated[
        int | None, typer.Option(min=1, help="Training episodes per trial.")
    ] = None,
    experiment: Annotated[str | None, typer.Option(help="MLflow experiment.")] = None,
    tracking_uri: Annotated[str | None, typer.Option(help="MLflow tracking URI.")] = None,
    out: Annotated[
        Path,
        typer.Option("--runs", "--out", help=f"Folder of the stores and results{OLD}."),
    ] = Path("runs"),
) -> None:
    """Tune a run spec with optuna (TPE; median or Hyperband pruning); re-run to resume."""
    from navbench.tuning.sweep import check_budget, default_storage, load_sweep, run_sweep

    with bad_input():
        loaded, base = load_sweep(sweep_file, study, episodes)
        _check_stores(out, tracking_uri, storage)
        check_budget(loaded, base, storage or default_storage(out))
    from navbench.training.budget import budget_warning
    from navbench.tuning.pruning import describe

    console.print(describe(loaded), highlight=False)
    varied = {*loaded.space, *(loaded.grid or {})} & {"algo.learning_starts", "train.episodes"}
    short = None if varied else budget_warning(base, base.train.episodes)  # the base's budget
    if short is not None:  # e.g. --episodes 150 with 2 000 transitions to start
        console.print(f"[yellow]warning:[/] each trial's {short}", highlight=False)
    try:
        result = run_sweep(
            sweep_file, trials, workers, storage, out, tracking_uri, experiment, study, episodes
        )
    except KeyboardInterrupt:  # outside its trials (the stores' opening; a second as it closes)
        errors.print("sweep stopped (Ctrl-C) outside its trials; the same command goes on")
        raise typer.Exit(INTERRUPTED) from None
    from navbench.tuning.stopping import STOP
    from navbench.tuning.sweep import ROUNDS, unfinished

    name = result.study_name
    _print_study(result, out, storage or default_storage(out))
    left = unfinished(result, loaded, trials)
    what = "grid points" if loaded.grid else "trials"
    if left and STOP.is_set():  # stopped when asked: no error, and 130 as train's Ctrl-C
        console.print(f"study {name}: stopped with {left} {what} to go; the same command goes on")
        raise typer.Exit(INTERRUPTED)
    if left:
        raise fail(
            f"study {name}: {left} {what} not finished after {ROUNDS} passes in a row that "
            "finished nothing (the trials' errors are above); run the same command again to retry",
            code=1,
        )
