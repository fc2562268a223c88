"""``navbench train``: a spec (file, ``--set``, shortcut flags) trained and tracked, or a
stopped run resumed."""

from __future__ import annotations

import contextlib
import time
from collections.abc import Iterator
from contextlib import nullcontext
from pathlib import Path
from typing import Annotated, Any

import typer

from navbench.cli.app import INTERRUPTED, SetOption, SpecFile, app, bad_input, console, fail
from navbench.cli.display import phase_table
from navbench.cli.shortcuts import (
    Algo,
    Device,
    Episodes,
    Experiment,
    MapOption,
    NoiseStd,
    Obstacles,
    Out,
    Seeds,
    TrackingUri,
    check_runs_folder,
    shortcuts_in,
)


def _checked_spec(
    spec_file: Path | None, set_: list[str] | None, flags: dict[str, object]
) -> tuple[Any, Any]:
    """The spec to train, checked, and a tracker on its store (raises on bad input)."""
    from navbench.spec import load_spec
    from navbench.tracking import Tracker
    from navbench.training.run import check_trainable

    spec = load_spec(spec_file, set_ or [], flags)
    check_trainable(spec)
    check_runs_folder(spec, flags)  # checkpoints and artifacts go there
    return spec, Tracker.connect(spec.tracking.tracking_uri, spec.tracking.out)


@contextlib.contextmanager
def stopped_by_outage() -> Iterator[None]:
    """A run stopped because its tracking server stayed away: one line, exit code 1."""
    from navbench.training.tracked_loop import TrackingOutageError

    try:
        yield
    except TrackingOutageError as error:
        raise fail(str(error), code=1) from None


Resume = Annotated[
    str | None,
    typer.Option(
        help="Continue the training run with this MLflow run id; 'latest': the newest one "
        "that can be resumed ('latest:<run name>': of that name)."
    ),
]
Quiet = Annotated[bool, typer.Option("--quiet", "-q", help="No progress display.")]
Profile = Annotated[
    bool, typer.Option("--profile", help="At the end, print where the time went, by phase.")
]


@app.command()
def train(
    spec_file: SpecFile = None,
    algo: Algo = None,
    noise_std: NoiseStd = None,
    episodes: Episodes = None,
    seeds: Seeds = None,
    obstacles: Obstacles = None,
    map_: MapOption = None,
    experiment: Experiment = None,
    tracking_uri: TrackingUri = None,
    out: Out = None,
    device: Device = None,
    set_: SetOption = None,
    resume: Resume = None,
    quiet: Quiet = False,
    profile: Profile = False,
) -> None:
    """Train a population (one agent per seed) and track it in MLflow."""
    from navbench.cli.display import TrainDisplay, stop_on_interrupt
    from navbench.profiling import recording
    from navbench.spec import DEFAULT_RUNS_DIR
    from navbench.training import run as exp

    display = TrainDisplay(console, quiet=quiet)
    with bad_input():  # everything that can be wrong with the input is checked here
        if resume is not None:
            given = (spec_file, algo, noise_std, episodes, seeds, obstacles, map_, experiment)
            if set_ or any(v is not None for v in given):
                raise ValueError(
                    "--resume: continues a run as it was specified; drop the other options"
                )
            stopped = exp.open_resume(resume, tracking_uri, out or DEFAULT_RUNS_DIR, device)
            if stopped.restarted:
                console.print(
                    f"run {stopped.parent_run_id} stopped before its first checkpoint: training "
                    "it again from the beginning under the same run (nothing is lost but time)",
                    highlight=False,
                )
        else:
            flags = shortcuts_in(locals())
            spec, tracker = _checked_spec(spec_file, set_, flags)
    start = time.perf_counter()
    with (
        stop_on_interrupt(display) as stop,
        display,
        recording() if profile else nullcontext({}) as phases,
        stopped_by_outage(),
    ):
        if resume is not None:
            outcome = exp.resume(stopped, observer=display, should_stop=stop)
        else:
            outcome = exp.train(spec, observer=display, should_stop=stop, tracker=tracker)
    display.summary(outcome)
    if profile:
        console.print(phase_table(phases, time.perf_counter() - start))
    if not outcome.finished:  # stopped (Ctrl-C, SIGTERM): saved, resumable, and not a success
        raise typer.Exit(INTERRUPTED)
