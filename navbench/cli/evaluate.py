"""``navbench evaluate``: policies, runs or a baseline on held-out scenarios."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console

from navbench.cli.app import INTERRUPTED, app, bad_input, console, errors

Target = Annotated[
    str | None,
    typer.Argument(
        metavar="TARGET",
        help="Training run id, 'latest', 'latest:<run name>', a trainer checkpoint, a "
        "policy file, a Stable-Baselines3 model (.zip) or a module:function controller.",
    ),
]

Baseline = Annotated[str | None, typer.Option(help="Evaluate a baseline instead (e.g. reactive).")]

EnvFrom = Annotated[
    str | None,
    typer.Option(
        help="Evaluate a baseline or outside agent in this world: a spec file, a run "
        "(id, latest) or a policy file (default: the paper's room)."
    ),
]

Experiment = Annotated[
    str | None,
    typer.Option(
        help="MLflow experiment of a baseline's or outside agent's run (default: that of "
        "--env-from's spec, run or policy, else navbench)."
    ),
]

Episodes = Annotated[
    int | None,
    typer.Option(
        min=1,
        help="Held-out episodes per condition and seed (default: the run's eval: section, or "
        "1000).",
    ),
]

Obstacles = Annotated[
    str | None,
    typer.Option(help="Obstacle counts, e.g. 100,150,200 (default: the run's eval:)."),
]

Fault = Annotated[
    str | None,
    typer.Option(help="Fault mode: none, delay or runaway (default: the run's eval:)."),
]

FaultProbs = Annotated[
    str | None,
    typer.Option(
        "--fault-probs",
        "--fault-prob",
        help="Fault probabilities, e.g. 0,0.1,0.2 (default: the run's eval:; the spec's "
        "fault_probs; --fault-prob: its old spelling, kept for this release).",
    ),
]

SensorNoise = Annotated[
    str | None,
    typer.Option(help="Sensor noise stds, e.g. 0,0.05,0.1 (default: the run's eval:)."),
]

Maps = Annotated[
    str | None,
    typer.Option(
        "--maps",
        "--map",  # render's spelling: one map is a list of one
        help="A map world's maps to play instead of its own, comma-separated (map YAMLs or "
        "packaged names): maps never trained on (default: the run's maps, each scored apart).",
    ),
]
Out = Annotated[Path | None, typer.Option(help="Write episodes.csv and summary.csv here.")]

TrackingUri = Annotated[str | None, typer.Option(help="MLflow tracking URI.")]

Runs = Annotated[Path, typer.Option(help="Folder of the local store.")]

Spl = Annotated[bool, typer.Option(help="Plan every scenario with the oracle for SPL (slower).")]

Quiet = Annotated[bool, typer.Option("--quiet", "-q", help="Only the table.")]

Videos = Annotated[
    int,
    typer.Option(
        min=0,
        help="Log this many episode videos (MP4) per condition and seed to the run's MLflow "
        "artifacts (videos/<condition>/), from the first held-out scenario on.",
    ),
]


def _print_tables(summary_rows: list[dict]) -> None:
    """Print the evaluation's tables: the summary, then the motion and pedestrian metrics
    where any condition has them (100 columns wide when the output is not a terminal)."""
    from navbench.cli.display import evaluation_table

    screen = console if console.is_terminal else Console(width=100)
    screen.print(evaluation_table(summary_rows))
    for kind in ("motion", "pedestrians"):
        table = evaluation_table(summary_rows, kind)
        if len(table.columns) > 3:  # more than who and where
            screen.print(table)


@app.command()
def evaluate(
    target: Target = None,
    algo: Baseline = None,
    env_from: EnvFrom = None,
    experiment: Experiment = None,
    episodes: Episodes = None,
    obstacles: Obstacles = None,
    fault: Fault = None,
    fault_prob: FaultProbs = None,
    sensor_noise: SensorNoise = None,
    maps: Maps = None,
    out: Out = None,
    tracking_uri: TrackingUri = None,
    runs: Runs = Path("runs"),
    spl: Spl = True,
    quiet: Quiet = False,
    videos: Videos = 0,
) -> None:
    """Evaluate policies or a baseline on held-out scenarios, with 95 % intervals.

    The scenarios are the same for every algorithm; results go to the training run when given
    one (or to a run of their own for a baseline). Options left out take the training run's
    ``eval:`` section (navbench's defaults for anything else).
    """
    from navbench.atomic import check_writable_folder
    from navbench.evaluation import targets as exp

    flags = {"obstacles": obstacles, "fault": fault, "fault_probs": fault_prob}
    flags |= {"sensor_noise": sensor_noise, "episodes": episodes}
    with bad_input():
        if out is not None:  # before the episodes: their CSVs would be lost
            check_writable_folder(out, "--out")
        resolved, conds, episodes = exp.prepare_evaluation(
            target, algo, env_from, experiment, tracking_uri, runs, maps, **flags
        )
        if videos:
            _check_videos(resolved)
    latest = target == "latest" or (target or "").startswith("latest:")
    if latest and resolved.tracker is not None and not quiet:
        _say_which(resolved, target)

    files, stopped = _played(resolved, conds, episodes, out, spl, quiet)
    if videos and not stopped:
        _log_videos(resolved, conds, videos, episodes)
    for file in files:
        console.print(f"wrote {file}")
    if stopped:  # a Ctrl-C while the results were written: held until they were whole
        errors.print(f"evaluate stopped (Ctrl-C) once its results were logged{_no_videos(videos)}")
        raise typer.Exit(INTERRUPTED)


def _played(resolved, conds, episodes: int, out: Path | None, spl: bool, quiet: bool) -> tuple:
    """:func:`_evaluated`'s files and held Ctrl-C; a Ctrl-C that stopped it is said in one
    line (what was logged) and exits 130."""
    from navbench.evaluation.recording import discarded_if_unfinished
    from navbench.interrupts import StoppedHalfDone

    try:
        with discarded_if_unfinished(resolved):  # a baseline's own run, unless all is logged
            return _evaluated(resolved, conds, episodes, out, spl, quiet)
    except StoppedHalfDone:  # a second Ctrl-C while they were written
        kept = (
            "its own run is deleted, nothing kept"
            if resolved.own_run
            else "the training run's seeds may hold some of them (evaluate again to make them"
            " whole)"
        )
        errors.print(f"evaluate stopped (a second Ctrl-C) while its results were written: {kept}")
        raise typer.Exit(INTERRUPTED) from None
    except KeyboardInterrupt:  # results are logged and written at the end, all of them
        errors.print("evaluate stopped (Ctrl-C): nothing logged to MLflow or written")
        raise typer.Exit(INTERRUPTED) from None


def _say_which(resolved, target: str) -> None:
    """Name the run ``latest`` (or ``latest:NAME``) resolved to: the newest of the whole store,
    whichever experiment it is in."""
    import datetime

    from rich.markup import escape

    run = resolved.tracker.get_run(resolved.parent_run_id)
    started = datetime.datetime.fromtimestamp(run.info.start_time / 1000).strftime("%Y-%m-%d %H:%M")
    console.print(
        f"{escape(target)}: run {run.info.run_id} named {escape(run.info.run_name)}, experiment"
        f" {escape(resolved.experiment or '-')}, started {started}",
        highlight=False,
        soft_wrap=True,
    )


def _no_videos(videos: int) -> str:
    return "; no videos made" if videos else ""


def _evaluated(
    resolved, conds, episodes: int, out: Path | None, spl: bool, quiet: bool
) -> tuple[list, bool]:
    """Play the evaluation, print its tables, write its CSVs (under ``out``) and log it, a
    Ctrl-C while it writes held until all is written; returns the files written and whether
    a Ctrl-C was held."""
    from navbench.evaluation.conditions import evaluate_agents, write_csvs
    from navbench.interrupts import held_interrupt

    total, started = len(resolved.agents) * len(conds), time.monotonic()
    done = [0]

    def note(agent, cond) -> None:
        done[0] += 1
        if not quiet:
            who = agent.algo if agent.seed is None else f"{agent.algo} seed {agent.seed}"
            left = _time_left(time.monotonic() - started, done[0] - 1, total)
            line = f"[dim]{who}: {cond.label} ({done[0]} of {total}{left})[/]"
            console.print(line, highlight=False)

    params, world = resolved.env_params, resolved.env_name
    episode_rows, summary_rows = evaluate_agents(
        resolved.agents, conds, episodes, params, world, note, spl=spl
    )
    _print_tables(summary_rows)
    with held_interrupt(errors.print, "writing the results") as held:
        files = write_csvs(out, episode_rows, summary_rows) if out is not None else []
        _record(resolved, (episode_rows, summary_rows, files), quiet)
    return files, held.interrupted


def _time_left(elapsed_s: float, finished: int, total: int) -> str:
    """``"; about N s left"`` at the pace of the ``finished`` of ``total`` evaluations so far
    (minutes past 2 minutes); "" before the first has finished."""
    if finished == 0:
        return ""
    left = elapsed_s / finished * (total - finished)
    return f"; about {left / 60:.0f} min left" if left >= 120 else f"; about {left:.0f} s left"


def _record(resolved, results: tuple[list, list, list], quiet: bool) -> None:
    """Log the evaluation (episodes, summary rows, CSV files) to its MLflow run and say so;
    a file's evaluation, which belongs to no run, says that it is not logged."""
    from navbench.evaluation.recording import record_evaluation

    if resolved.tracker is not None:
        record_evaluation(resolved, *results)
        where = f" (experiment {resolved.experiment})" if resolved.experiment else ""
        console.print(f"logged to MLflow run {resolved.parent_run_id}{where}", highlight=False)
    elif not quiet:
        keep = "" if results[2] else "; --out FOLDER keeps the CSVs"
        console.print(
            "[dim]not logged to MLflow: a policy or checkpoint file belongs to no run"
            f" (evaluate the training run it came from to log the results){keep}[/]",
            highlight=False,
        )


def _check_videos(resolved) -> None:
    """``ValueError`` (before anything is evaluated) unless ``--videos`` can be made: a run to
    log them to and a world navbench draws."""
    from navbench.evaluation.videos import require_scene

    if resolved.tracker is None:
        raise ValueError(
            "--videos: videos go to an MLflow run; evaluate a training run or a baseline, "
            "or film a file with navbench render"
        )
    require_scene(resolved.env_name, "--videos")


def _log_videos(resolved, conds, count: int, episodes: int) -> None:
    from navbench.evaluation.videos import log_videos

    with bad_input(), console.status(f"filming {count} episode(s) per condition and seed"):
        logged = log_videos(resolved, conds, count, episodes)
    videos = "video" if len(logged) == 1 else "videos"
    console.print(f"logged {len(logged)} {videos} under videos/", highlight=False)
