"""``navbench spec show | validate | schema``."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer
from rich import box
from rich.table import Table
from rich.text import Text

from navbench.cli.app import SetOption, SpecFile, bad_input, console, fail, spec_app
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


@spec_app.command("show")
def spec_show(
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
) -> None:
    """Print the spec as it will be used (every hyperparameter resolved), as YAML with a
    comment per value: file, flag, preset (the algorithm's) or default (navbench's). Takes
    navbench train's shortcut flags."""
    from navbench.spec.explain import explained, refuse_sweep_file

    with bad_input():
        flags = shortcuts_in(locals())
        if spec_file is not None:
            refuse_sweep_file(spec_file)
        text = explained(spec_file, set_ or [], flags)
    print(text, end="")


@spec_app.command("validate")
def spec_validate(
    spec_file: Annotated[Path, typer.Argument(help="Spec file to check.")],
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
) -> None:
    """Check a spec as navbench train would (its fields, a baseline named to train, the world's
    and the learner's contracts), with train's shortcut flags; exit 0 if valid, 2 with one line
    per problem otherwise, every problem at once. A sweep or campaign file is named, with the
    command that runs it."""
    from navbench.spec import load_spec
    from navbench.spec.explain import refuse_sweep_file
    from navbench.training.run import check_trainable

    with bad_input():
        flags = shortcuts_in(locals())
        refuse_sweep_file(spec_file)
        spec = load_spec(spec_file, set_ or [], flags)
        check_trainable(spec)  # the checks navbench train makes: one check for both
        check_runs_folder(spec, flags)
    seeds = len(spec.train.seeds)
    console.print(
        f"[green]valid[/]: {spec_file} ({spec.algo.name}, {spec.train.episodes} episodes "
        f"x {seeds} seed{'s' if seeds != 1 else ''})"
    )


Fields = Annotated[
    bool,
    typer.Option(
        "--fields", help="A table per section to read (field, type, default, meaning) instead."
    ),
]
FieldsAlgo = Annotated[
    str | None,
    typer.Option(
        "--algo", help="With --fields: this algorithm's hyperparameters (default: dl-ddpg)."
    ),
]


FieldsEnv = Annotated[
    str | None,
    typer.Option(
        "--env",
        help="With --fields: this world's parameters, e.g. navbench/IndoorNavMap-v0 "
        "(default: the lattice room; navbench list envs).",
    ),
]


@spec_app.command("schema")
def spec_schema(
    out: Annotated[Path | None, typer.Option(help="Write the JSON schema here.")] = None,
    fields: Fields = False,
    algo: FieldsAlgo = None,
    env: FieldsEnv = None,
) -> None:
    """The RunSpec JSON schema (for editors and validators), each algorithm's fields included;
    with --fields, every field as a table: its type and bounds, default and meaning."""
    from navbench.atomic import atomic_write_text, check_writable_file
    from navbench.spec import spec_json_schema

    if fields:
        if out is not None:
            raise fail("--out: writes the JSON schema; --fields prints tables, drop one of them")
        with bad_input():
            _print_fields(algo, env)
        return
    if algo is not None:
        raise fail("--algo: goes with --fields (the JSON schema has every algorithm's fields)")
    if env is not None:
        raise fail("--env: goes with --fields (the JSON schema's env section takes any world)")
    text = json.dumps(spec_json_schema(), indent=2)
    if out is None:
        print(text)
    else:
        with bad_input():
            check_writable_file(out, "--out")
        atomic_write_text(out, text + "\n")
        console.print(f"schema written to {out}")


def _print_fields(algo: str | None, env: str | None = None) -> None:
    """A rich table per spec section; the algo one with ``algo``'s hyperparameters, the env
    one with world ``env``'s parameters."""
    from navbench.agents import ALGOS
    from navbench.spec import AlgoSection
    from navbench.spec.fields import spec_fields

    name = algo or AlgoSection.model_fields["name"].default
    titles = {"algo": f"algo: ({name})", "env": f"env: ({env})" if env else "env:"}
    for section, rows in spec_fields(name, env).items():
        title = titles.get(section, f"{section}:")
        table = Table(title=title, title_justify="left", box=box.SIMPLE_HEAD)
        widest = max((len(row.key) for row in rows), default=5)
        table.add_column("field", no_wrap=True, min_width=widest)
        table.add_column("type", overflow="fold", max_width=16)  # folded, never cut short
        table.add_column("default", overflow="fold", max_width=12)
        table.add_column("meaning", overflow="fold", min_width=20)
        for row in rows:  # Text: "[int, int]" is a value, not rich markup
            table.add_row(*(Text(cell) for cell in (row.key, row.type, row.default, row.meaning)))
        console.print(table)
    others = ", ".join(entry.name for entry in ALGOS if entry.name != name)
    console.print(
        f"algo: takes the chosen algorithm's own keys; another's: navbench spec schema "
        f"--fields --algo NAME ({others}). A key left out or null takes the preset's value."
        " env: another world's keys: --fields --env NAME (navbench list envs).",
        highlight=False,
    )
