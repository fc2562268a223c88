"""``navbench spec show | validate | schema``."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from navbench.cli.app import SetOption, SpecFile, bad_input, console, spec_app
from navbench.cli.shortcuts import (
    Algo,
    Device,
    Episodes,
    Experiment,
    NoiseStd,
    Obstacles,
    Out,
    Seeds,
    TrackingUri,
    shortcuts,
)


@spec_app.command("show")
def spec_show(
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
) -> None:
    """Print the spec as it will be used (every hyperparameter resolved), as YAML with a
    comment per value: file, flag, preset (the algorithm's) or default (navbench's). Takes
    navbench train's shortcut flags."""
    from navbench.spec.explain import explained, refuse_sweep_file

    with bad_input():
        flags = shortcuts(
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
        if spec_file is not None:
            refuse_sweep_file(spec_file)
        text = explained(spec_file, set_ or [], flags)
    print(text, end="")


@spec_app.command("validate")
def spec_validate(
    spec_file: Annotated[Path, typer.Argument(help="Spec file to check.")], set_: SetOption = None
) -> None:
    """Check a spec as navbench train would (its fields, a baseline named to train, the world's
    and the learner's contracts); exit 0 if valid, 2 with one line per problem otherwise, every
    problem at once. A sweep or campaign file is named, with the command that runs it."""
    from navbench.spec import load_spec
    from navbench.spec.explain import refuse_sweep_file
    from navbench.training.run import check_trainable

    with bad_input():
        refuse_sweep_file(spec_file)
        spec = load_spec(spec_file, set_ or [])
        check_trainable(spec)  # the check navbench train makes: one check for both
    seeds = len(spec.train.seeds)
    console.print(
        f"[green]valid[/]: {spec_file} ({spec.algo.name}, {spec.train.episodes} episodes "
        f"x {seeds} seed{'s' if seeds != 1 else ''})"
    )


@spec_app.command("schema")
def spec_schema(
    out: Annotated[Path | None, typer.Option(help="Write the JSON schema here.")] = None,
) -> None:
    """The RunSpec JSON schema (for editors and validators), each algorithm's fields included."""
    from navbench.atomic import atomic_write_text
    from navbench.spec import spec_json_schema

    text = json.dumps(spec_json_schema(), indent=2)
    if out is None:
        print(text)
    else:
        atomic_write_text(out, text + "\n")
        console.print(f"schema written to {out}")
