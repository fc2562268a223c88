"""``navbench bench env`` and ``navbench bench train``: throughput tables (or JSON)."""

from __future__ import annotations

import json
from typing import Annotated

import typer
from rich.table import Table

from navbench.cli.app import bench_app, console, fail, parse_counts


@bench_app.command("env")
def bench_env_command(
    obstacles: Annotated[int, typer.Option(help="Cylinders per world.")] = 200,
    repeats: Annotated[int, typer.Option(min=1, help="Timed repeats (median reported).")] = 5,
    sizes: Annotated[
        str, typer.Option(help="Comma-separated robot counts N of the vector env.")
    ] = "1,64,1024",
    as_json: Annotated[bool, typer.Option("--json", help="Print JSON only.")] = False,
    env: Annotated[str, typer.Option(help="World (navbench list envs).")] = "navbench/IndoorNav-v0",
) -> None:
    """Robot-steps per second of the native vector env (N = 1, 64, 1024) and the single env."""
    from navbench.bench import bench_env

    counts = parse_counts(sizes, "--sizes")
    if not as_json:
        console.print(f"[dim]timing {env} at {obstacles} obstacles, {repeats} repeats...[/]")
    try:
        result = bench_env(sizes=counts, obstacles=obstacles, repeats=repeats, env=env)
    except (ValueError, KeyError) as error:
        raise fail(str(error.args[0] if isinstance(error, KeyError) else error)) from None
    if as_json:
        print(json.dumps(result))
        return
    table = Table("env", "robots", "robot-steps/s", title=f"{env}, {obstacles} obstacles")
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
    """Agent-steps per second of TD3 training for populations of K agents, against SB3.

    One update per step; Stable-Baselines3's TD3 runs on the same env in the same run.
    """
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
    if "sb3_skipped" in result:
        console.print(f"[yellow]SB3 row skipped:[/] {result['sb3_skipped']}")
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
