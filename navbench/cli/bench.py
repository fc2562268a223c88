"""``navbench bench env``, ``train``, ``run`` and ``readme``: throughput tables (or JSON, or
Markdown)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.table import Table

from navbench.cli.app import SetOption, bad_input, bench_app, console, fail, parse_counts


@bench_app.command("env")
def bench_env_command(
    obstacles: Annotated[int, typer.Option(help="Cylinders per world.")] = 200,
    repeats: Annotated[int, typer.Option(min=1, help="Timed repeats (median reported).")] = 5,
    sizes: Annotated[
        str, typer.Option(help="Comma-separated robot counts N of the vector env.")
    ] = "1,64,1024",
    as_json: Annotated[bool, typer.Option("--json", help="Print JSON only.")] = False,
    env: Annotated[str, typer.Option(help="World (navbench list envs).")] = "navbench/IndoorNav-v0",
    map_sizes: Annotated[
        str,
        typer.Option(
            help="Robot counts N of the map world's row (the Willow office); '' for none."
        ),
    ] = "1024",
) -> None:
    """Robot-steps per second of the native vector env (N = 1, 64, 1024), the single env, and
    the map world on the Willow office (N = 1024), in one run."""
    from navbench.bench import bench_env

    counts = parse_counts(sizes, "--sizes")
    on_map = parse_counts(map_sizes, "--map-sizes") if map_sizes.strip() else []
    if not as_json:
        console.print(f"[dim]timing {env} at {obstacles} obstacles, {repeats} repeats...[/]")
    try:
        result = bench_env(
            sizes=counts, obstacles=obstacles, repeats=repeats, env=env, map_sizes=on_map
        )
    except (ValueError, KeyError) as error:
        raise fail(str(error.args[0] if isinstance(error, KeyError) else error)) from None
    if as_json:
        print(json.dumps(result))
        return
    table = Table("env", "robots", "robot-steps/s", title=f"{env}, {obstacles} obstacles")
    for n, sps in result["vector"].items():  # type: ignore[union-attr]
        table.add_row("vector (native)", n, f"{sps:,.0f}")
    table.add_row("single (gymnasium.make)", "1", f"{result['single']:,.0f}")
    for n, sps in result.get("map", {}).items():  # type: ignore[attr-defined]
        table.add_row("map world, Willow office (vector)", n, f"{sps:,.0f}")
    console.print(table)


#: Timed steps of ``navbench bench train --long``.
LONG_STEPS = 20_000


def _learners(algos: str) -> list[str]:
    """The algorithm names of a comma-separated ``--algos``; fails (one line) on a name that
    is not a registered learning algorithm."""
    from navbench.agents import ALGOS

    names = [a.strip() for a in algos.split(",") if a.strip()]
    for name in names:
        if name not in ALGOS or not ALGOS.get(name).learning:
            learners = ", ".join(n for n in ALGOS.names() if ALGOS.get(n).learning)
            raise fail(f"--algos: {name!r} is not a learning algorithm (one of: {learners})")
    return names


@bench_app.command("train")
def bench_train_command(
    obstacles: Annotated[int, typer.Option(help="Cylinders per world.")] = 150,
    steps: Annotated[int, typer.Option(min=10, help="Timed env steps per repeat.")] = 300,
    repeats: Annotated[int, typer.Option(min=1, help="Timed repeats (median reported).")] = 3,
    sizes: Annotated[str, typer.Option(help="Comma-separated population sizes K.")] = "1,4,8,16",
    algos: Annotated[str, typer.Option(help="Comma-separated algorithms to time.")] = "td3,sac",
    sb3: Annotated[bool, typer.Option(help="Also time Stable-Baselines3's TD3.")] = True,
    profile: Annotated[
        bool, typer.Option("--profile", help="Also print where a step's time goes, by phase.")
    ] = False,
    long: Annotated[
        bool,
        typer.Option(
            "--long",
            help=f"A long run: {LONG_STEPS:,} timed steps, one repeat (slow-downs that appear "
            "deep into training show; overrides --steps and --repeats).",
        ),
    ] = False,
    as_json: Annotated[bool, typer.Option("--json", help="Print JSON only.")] = False,
) -> None:
    """Agent-steps per second of training for populations of K agents, against SB3.

    One update per step; beside each figure, the floor (the step's matrix products alone, timed
    on this machine) and the fraction of it reached. Stable-Baselines3's TD3 runs on the same
    env in the same run. --long times 20 000 steps, where short runs miss what happens deep
    into training.
    """
    from navbench.bench import bench_train

    counts = parse_counts(sizes, "--sizes")
    names = _learners(algos)
    if long:
        steps, repeats = LONG_STEPS, 1
    if not as_json:
        console.print(
            f"[dim]timing training at {obstacles} obstacles, {steps:,} steps, "
            f"{repeats} repeats...[/]"
        )
    result = bench_train(
        sizes=counts,
        obstacles=obstacles,
        steps=steps,
        repeats=repeats,
        include_sb3=sb3,
        algos=names,
        profile=profile,
    )
    if as_json:
        print(json.dumps(result))
        return
    if "sb3_skipped" in result:
        console.print(f"[yellow]SB3 row skipped:[/] {result['sb3_skipped']}")
    console.print(throughput_table(result, obstacles))
    if profile:
        for name in names:
            console.print(profile_table(result["profile"][name], name))  # type: ignore[index]


def throughput_table(result: dict[str, Any], obstacles: int) -> Table:
    """The rich table of :func:`~navbench.bench.bench_train`'s result."""
    from navbench.bench.markdown import train_rows

    table = Table(
        "trainer",
        "K",
        "threads",
        "agent-steps/s",
        "floor",
        "of floor",
        "vs SB3",
        title=f"training throughput, {obstacles} obstacles (K agents)",
    )
    for row in train_rows(result, "SB3 td3"):
        table.add_row(*row)
    return table


def profile_table(profile: dict[str, dict[str, float]], algo: str) -> Table:
    """Milliseconds per step by phase, one column per population size."""
    sizes = list(profile)
    table = Table("phase", *[f"K={k} ms/step" for k in sizes], title=f"where a {algo} step goes")
    phases = [p for p in next(iter(profile.values())) if p not in ("other", "total")]
    for name in [*phases, "other", "total"]:
        table.add_row(name, *[f"{profile[k].get(name, 0.0):.3f}" for k in sizes])
    return table


@bench_app.command("run")
def bench_run_command(
    spec_file: Annotated[Path, typer.Argument(help="The run spec, e.g. examples/paper/td3.yaml.")],
    seed: Annotated[int, typer.Option(min=0, help="The one seed trained.")] = 0,
    episodes: Annotated[
        int | None, typer.Option(min=1, help="Episodes (default: the spec's).")
    ] = None,
    sb3: Annotated[
        bool, typer.Option(help="Then Stable-Baselines3 on as many robot-steps (TD3, DDPG).")
    ] = True,
    repeats: Annotated[
        int,
        typer.Option(
            min=1, help="Pairs of runs, the order turned each pair; medians are reported."
        ),
    ] = 1,
    set_: SetOption = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print JSON only.")] = False,
) -> None:
    """One seed of a spec trained end to end (validations, logging, checkpoints; a temporary
    store), then Stable-Baselines3's TD3 or DDPG with the spec's settings on as many
    robot-steps, one after the other: wall times and the ratio (with --repeats, the medians
    of that many pairs)."""
    from navbench.bench.end_to_end import SB3_ALGOS, UnequalRunsError, bench_end_to_end
    from navbench.bench.sb3 import SB3_MISSING, sb3_installed
    from navbench.spec import load_spec
    from navbench.training.run import check_trainable

    with bad_input():
        spec = load_spec(spec_file, set_ or [])
        check_trainable(spec)
    if sb3 and not sb3_installed():
        raise fail(f"--sb3: {SB3_MISSING}; or pass --no-sb3")
    if sb3 and spec.algo.name not in SB3_ALGOS:
        raise fail(
            f"--sb3: SB3 runs {', '.join(SB3_ALGOS)} specs, not {spec.algo.name}; pass --no-sb3"
        )
    if not as_json:
        then = ", then SB3" if sb3 else ""
        console.print(f"[dim]training {spec_file} with seed {seed}{then} (minutes)...[/]")

    def said(line: str) -> None:
        if not as_json and repeats > 1:
            console.print(f"[dim]{line}[/]")

    try:
        result = bench_end_to_end(spec, seed, episodes, sb3, repeats, said)
    except UnequalRunsError as error:
        raise fail(f"--repeats: {error}", code=1) from None
    if as_json:
        print(json.dumps(result))
        return
    if repeats > 1:
        console.print(pairs_table(result["pairs"]))
    console.print(result_table(result, spec_file, repeats))


def result_table(result: dict[str, Any], spec_file: Path, repeats: int) -> Table:
    """``navbench bench run``'s result: each side's wall seconds (medians of ``repeats``),
    robot-steps, robot-steps per second and navbench's ratio to SB3."""
    title = str(spec_file) + (f", medians of {repeats} pairs" if repeats > 1 else "")
    table = Table("trainer", "wall s", "robot-steps", "robot-steps/s", "vs SB3", title=title)
    for name in ("navbench", "sb3"):
        if name in result:
            side = result[name]
            ratio = (
                f"{result['speedup']:.2f}x" if name == "navbench" and "speedup" in result else ""
            )
            rate = side["robot_steps"] / side["seconds"]
            table.add_row(
                name, f"{side['seconds']:.1f}", f"{side['robot_steps']:,}", f"{rate:,.0f}", ratio
            )
    return table


def pairs_table(pairs: list[dict[str, Any]]) -> Table:
    """The pairs of ``navbench bench run --repeats``: who ran first, seconds, ratio (the SB3
    columns where SB3 ran)."""
    with_sb3 = "sb3_s" in pairs[0]
    columns = ["pair", "first", "navbench s"] + (["SB3 s", "vs SB3"] if with_sb3 else [])
    table = Table(*columns, title="pairs")
    for i, pair in enumerate(pairs, 1):
        row = [str(i), pair["first"], f"{pair['navbench_s']:.1f}"]
        if with_sb3:
            row += [f"{pair['sb3_s']:.1f}", f"{pair['speedup']:.2f}x"]
        table.add_row(*row)
    return table


@bench_app.command("readme")
def bench_readme_command(
    write: Annotated[
        Path | None,
        typer.Option(
            help="Replace the marked speed block of this file (e.g. docs/background/speed.md)."
        ),
    ] = None,
    long: Annotated[
        bool,
        typer.Option(
            "--long",
            help=f"Time training as bench train --long does ({LONG_STEPS:,} steps per row, "
            "one repeat; about 20 minutes).",
        ),
    ] = False,
) -> None:
    """Both benchmarks, as docs/background/speed.md's tables (Markdown): at their defaults, or
    with training timed as bench train --long does.

    Prints the block; with --write, replaces the block between the file's
    '<!-- navbench bench readme: start -->' and '... end -->' lines. With --long the training
    rows are long runs, where slow-downs deep into training show.
    """
    from navbench.atomic import atomic_write_text, check_writable_folder
    from navbench.bench import bench_env, bench_train
    from navbench.bench.markdown import readme_block, replace_block
    from navbench.tracking import git_commit

    if write is not None:
        try:
            replace_block(write.read_text(), "")  # the markers must be there before timing
        except (OSError, ValueError) as error:
            raise fail(f"--write: {write}: {error}") from None
        try:  # the new file is written beside it (atomically), after the timing
            check_writable_folder(write.parent, "--write")
        except ValueError as error:
            raise fail(str(error)) from None
    length = "about 20 minutes" if long else "a few minutes"
    console.print(f"[dim]timing the env, then training ({length})...[/]")
    long_steps = LONG_STEPS if long else None
    env = bench_env()
    train = bench_train(steps=LONG_STEPS, repeats=1) if long else bench_train()
    block = readme_block(env, train, git_commit(), long_steps)
    if write is None:
        print(block)
        return
    atomic_write_text(write, replace_block(write.read_text(), block))
    console.print(f"wrote the speed block of {write}")


@bench_app.command("blas")
def bench_blas_command(
    sizes: Annotated[str, typer.Option(help="Comma-separated population sizes K.")] = "1,8,16",
    algos: Annotated[str, typer.Option(help="Comma-separated algorithms to time.")] = "td3",
    blocks: Annotated[
        int, typer.Option(min=1, help="Timed blocks of 100 steps per side (medians).")
    ] = 12,
    obstacles: Annotated[int, typer.Option(help="Cylinders per world.")] = 150,
    as_json: Annotated[bool, typer.Option("--json", help="Print JSON only.")] = False,
) -> None:
    """The compiled BLAS calls (OpenBLAS's AVX-512 kernels or torch's MKL; NAVBENCH_BLAS
    picks) against torch's own products: two populations of the same seeds stepping in turns
    in one process, and whether they end with the same weights (exit 1 where not)."""
    from navbench.bench.blas import bench_blas

    counts = parse_counts(sizes, "--sizes")
    names = _learners(algos)
    if not as_json:
        console.print(f"[dim]timing torch's products against the compiled calls, {blocks} "
                      "blocks of 100 steps each...[/]")  # fmt: skip
    result = bench_blas(sizes=counts, algos=names, blocks=blocks, obstacles=obstacles)
    if as_json:
        print(json.dumps(result))
        return
    if not result["rows"]:
        console.print("no compiled BLAS calls here: every product is torch's "
                      "(NAVBENCH_BLAS=torch, or no numba, or no MKL in torch)")  # fmt: skip
        return
    table = Table("trainer", "K", "torch ms/step", "library ms/step", "speed-up", "same weights",
                  title=f"compiled calls on {result['library']}")  # fmt: skip
    for algo, rows in result["rows"].items():
        for k, row in rows.items():
            same = "yes" if row["same_weights"] else "[red]no[/]"
            cells = (f"{row['torch_ms']:.3f}", f"{row['library_ms']:.3f}", f"{row['speedup']:.2f}x")
            table.add_row(f"navbench {algo}", k, *cells, same)
    console.print(table)
    differ = [f"{algo} K = {k}" for algo, rows in result["rows"].items()
              for k, row in rows.items() if not row["same_weights"]]  # fmt: skip
    if differ:
        which = ", ".join(differ)
        advice = "set NAVBENCH_BLAS=torch here and report it"
        message = f"the compiled calls trained other weights than torch's products ({which})"
        raise fail(f"{message}: {advice}", code=1)
