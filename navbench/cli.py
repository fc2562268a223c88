"""The ``navbench`` command line: parse, call the library, print with rich.

Heavy libraries (torch, mlflow, gymnasium, matplotlib) are imported inside the commands, so
``navbench --help`` starts fast.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table

app = typer.Typer(
    name="navbench",
    help="Train, evaluate, tune and compare deep-RL agents for indoor robot navigation.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
list_app = typer.Typer(help="List what is registered.", no_args_is_help=True)
bench_app = typer.Typer(help="Measure throughput (medians of repeated runs).", no_args_is_help=True)
app.add_typer(list_app, name="list")
app.add_typer(bench_app, name="bench")

console = Console()
errors = Console(stderr=True)


def fail(message: str, code: int = 2) -> typer.Exit:
    """Print one error line to stderr and return the Exit to raise (exit code 2 = bad input)."""
    errors.print(f"[bold red]error:[/] {message}", highlight=False)
    return typer.Exit(code)


def parse_counts(text: str, option: str) -> list[int]:
    """``"1,64,1024"`` -> ``[1, 64, 1024]``; a bad list exits with one error line."""
    try:
        counts = [int(part) for part in text.split(",") if part.strip()]
    except ValueError:
        counts = []
    if not counts or min(counts) < 1:
        raise fail(f"{option}: expected comma-separated integers >= 1, got {text!r}")
    return counts


@app.callback()
def main(
    version: Annotated[bool, typer.Option("--version", help="Print the version and exit.")] = False,
) -> None:
    """navbench: DDPG, DL-DDPG and TD3 for indoor robot navigation, tracked in MLflow."""
    if version:
        from navbench import __version__

        console.print(f"navbench {__version__}")
        raise typer.Exit()


@list_app.command("envs")
def list_envs() -> None:
    """Environments registered with navbench (including plugins)."""
    from navbench.envs import ENVS

    table = Table("name", "description", title="environments")
    for entry in ENVS:
        table.add_row(entry.name, entry.description)
    console.print(table)


@app.command()
def demo(
    obstacles: Annotated[
        int, typer.Option(help="Number of cylinders (0 to the lattice's 400 sites).")
    ] = 150,
    seed: Annotated[int, typer.Option(help="Scenario seed.")] = 0,
    out: Annotated[Path, typer.Option(help="Where to write the PNG.")] = Path("runs/demo.png"),
) -> None:
    """Drive one episode with the reactive controller and draw it (map + speed profile)."""
    from navbench.demo import run_demo

    try:
        result = run_demo(obstacles=obstacles, seed=seed, out=out)
    except ValueError as error:
        raise fail(str(error)) from None
    console.print(
        f"{result.outcome} after {result.steps} steps ({result.time_s:g} s, "
        f"{result.path_length_m:.1f} m driven); picture: [bold]{result.picture}[/]"
    )


@bench_app.command("env")
def bench_env_command(
    obstacles: Annotated[int, typer.Option(help="Cylinders per world.")] = 200,
    repeats: Annotated[int, typer.Option(min=1, help="Timed repeats (median reported).")] = 5,
    sizes: Annotated[
        str, typer.Option(help="Comma-separated robot counts N of the vector env.")
    ] = "1,64,1024",
    as_json: Annotated[bool, typer.Option("--json", help="Print JSON only.")] = False,
) -> None:
    """Robot-steps per second of the native vector env (N = 1, 64, 1024) and the single env."""
    from navbench.bench import bench_env

    counts = parse_counts(sizes, "--sizes")
    if not as_json:
        console.print(f"[dim]timing IndoorNav at {obstacles} obstacles, {repeats} repeats...[/]")
    try:
        result = bench_env(sizes=counts, obstacles=obstacles, repeats=repeats)
    except ValueError as error:
        raise fail(str(error)) from None
    if as_json:
        print(json.dumps(result))
        return
    table = Table("env", "robots", "robot-steps/s", title=f"IndoorNav-v0, {obstacles} obstacles")
    for n, sps in result["vector"].items():  # type: ignore[union-attr]
        table.add_row("vector (native)", n, f"{sps:,.0f}")
    table.add_row("single (gymnasium.make)", "1", f"{result['single']:,.0f}")
    console.print(table)


@bench_app.command("train")
def bench_train_command(
    obstacles: Annotated[int, typer.Option(help="Cylinders per world.")] = 150,
    steps: Annotated[int, typer.Option(min=10, help="Timed env steps per repeat.")] = 300,
    repeats: Annotated[int, typer.Option(min=1, help="Timed repeats (median reported).")] = 3,
    sizes: Annotated[str, typer.Option(help="Comma-separated population sizes K.")] = "1,4,8,16",
    sb3: Annotated[bool, typer.Option(help="Also time Stable-Baselines3's TD3.")] = True,
    as_json: Annotated[bool, typer.Option("--json", help="Print JSON only.")] = False,
) -> None:
    """Agent-steps per second of TD3 training (one update per step) for populations of K
    agents, against Stable-Baselines3's TD3 on the same env."""
    from navbench.bench import bench_train

    counts = parse_counts(sizes, "--sizes")
    if not as_json:
        console.print(f"[dim]timing TD3 training at {obstacles} obstacles, {repeats} repeats...[/]")
    result = bench_train(
        sizes=counts, obstacles=obstacles, steps=steps, repeats=repeats, include_sb3=sb3
    )
    if as_json:
        print(json.dumps(result))
        return
    sb3_sps = result.get("sb3_td3")
    table = Table(
        "trainer",
        "agents",
        "agent-steps/s",
        "per agent",
        "vs SB3 TD3",
        title=f"TD3 training, {obstacles} obstacles",
    )
    for k, sps in result["navbench"].items():  # type: ignore[union-attr]
        ratio = f"{sps / sb3_sps:.2f}x" if sb3_sps else "-"
        table.add_row("navbench population", k, f"{sps:,.0f}", f"{sps / int(k):,.0f}", ratio)
    if sb3_sps:
        table.add_row("stable-baselines3 TD3", "1", f"{sb3_sps:,.0f}", f"{sb3_sps:,.0f}", "1.00x")
    console.print(table)


@list_app.command("algos")
def list_algos() -> None:
    """Algorithms registered with navbench (learning ones and baselines, including plugins)."""
    from navbench.algos import ALGOS

    table = Table("name", "kind", "description", title="algorithms")
    for entry in ALGOS:
        table.add_row(
            entry.name, "learning" if entry.value.learning else "baseline", entry.description
        )
    console.print(table)


if __name__ == "__main__":
    app()
