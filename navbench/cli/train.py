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

from navbench.cli.app import OLD_OUT as OLD
from navbench.cli.app import SetOption, SpecFile, app, bad_input, console, fail
from navbench.cli.display import phase_table

#: The exit status of a training stopped before its budget (128 + SIGINT, as shells expect).
INTERRUPTED = 130


def _shortcuts(
    *,
    algo: str | None,
    noise_std: float | None,
    episodes: int | None,
    seeds: str | None,
    obstacles: str | None,
    experiment: str | None,
    tracking_uri: str | None,
    out: Path | None,
    device: str | None,
) -> dict[str, object]:
    from navbench.spec import parse_int_list, parse_obstacles

    return {
        "algo.name": algo,
        "algo.noise_std": noise_std,
        "train.episodes": episodes,
        "train.seeds": parse_int_list(seeds, "--seeds") if seeds is not None else None,
        "env.n_obstacles": parse_obstacles(obstacles) if obstacles is not None else None,
        "tracking.experiment": experiment,
        "tracking.tracking_uri": tracking_uri,
        "tracking.out": str(out) if out is not None else None,
        "train.device": device,
    }


def _checked_spec(
    spec_file: Path | None, set_: list[str] | None, shortcuts: dict[str, object]
) -> tuple[Any, Any]:
    """The spec to train, checked, and a tracker on its store (raises on bad input)."""
    from navbench.spec import load_spec
    from navbench.tracking import Tracker
    from navbench.training.run import check_trainable

    spec = load_spec(spec_file, set_ or [], shortcuts)
    check_trainable(spec)
    return spec, Tracker.connect(spec.tracking.tracking_uri, spec.tracking.out)


@contextlib.contextmanager
def stopped_by_outage() -> Iterator[None]:
    """A run stopped because its tracking server stayed away: one line, exit code 1."""
    from navbench.training.tracked_loop import TrackingOutageError

    try:
        yield
    except TrackingOutageError as error:
        raise fail(str(error), code=1) from None


Algo = Annotated[str | None, typer.Option(help="Algorithm (navbench list algos).")]
NoiseStd = Annotated[
    float | None,
    typer.Option(
        help="Replay noise std of any off-policy learner (algo.noise_std; td3 -> dl-td3)."
    ),
]
Episodes = Annotated[int | None, typer.Option(help="Training episodes per seed.")]
Seeds = Annotated[str | None, typer.Option(help="Seeds, e.g. 0,1,2 (one agent each).")]
Obstacles = Annotated[str | None, typer.Option(help="Obstacle count (150) or range (100-200).")]
Experiment = Annotated[str | None, typer.Option(help="MLflow experiment.")]
TrackingUri = Annotated[
    str | None, typer.Option(help="MLflow tracking URI (default: sqlite under --out).")
]
Out = Annotated[
    Path | None,
    typer.Option("--runs", "--out", help=f"Folder of the local store (default: runs){OLD}."),
]
Device = Annotated[
    str | None,
    typer.Option(help="Where the agents learn: cpu (default) or cuda; with --resume too."),
]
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
            given = (spec_file, algo, noise_std, episodes, seeds, obstacles, experiment)
            if set_ or any(v is not None for v in given):
                raise ValueError(
                    "--resume: continues a run as it was specified; drop the other options"
                )
            stopped = exp.open_resume(resume, tracking_uri, out or DEFAULT_RUNS_DIR, device)
        else:
            shortcuts = _shortcuts(
                algo=algo,
                noise_std=noise_std,
                episodes=episodes,
                seeds=seeds,
                obstacles=obstacles,
                experiment=experiment,
                tracking_uri=tracking_uri,
                out=out,
                device=device,
            )
            spec, tracker = _checked_spec(spec_file, set_, shortcuts)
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
