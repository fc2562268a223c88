"""``navbench list envs``, ``navbench list algos`` and ``navbench list metrics``."""

from __future__ import annotations

import typer
from rich.table import Table

from navbench.cli.app import console, list_app


@list_app.callback(invoke_without_command=True)
def list_everything(ctx: typer.Context) -> None:
    """Environments, algorithms and metrics (``navbench list envs`` / ``algos`` / ``metrics``
    for one of them)."""
    if ctx.invoked_subcommand is None:
        list_envs()
        list_algos()
        list_metrics()


@list_app.command("envs")
def list_envs() -> None:
    """Environments registered with navbench (including plugins)."""
    from navbench.envs import ENVS

    table = Table("name", "description", title="environments")
    for entry in ENVS:
        table.add_row(entry.name, entry.description)
    console.print(table)


@list_app.command("algos")
def list_algos() -> None:
    """Algorithms registered with navbench (learning ones and baselines, including plugins).

    "replay noise" is the default std of the noise added to s and s' in the replay
    (``--noise-std`` changes it for any off-policy learner; "-": no replay)."""
    from navbench.agents import ALGOS

    table = Table("name", "kind", "replay noise", "description", title="algorithms")
    for entry in ALGOS:
        algo = entry.value
        noise = algo.replay_noise
        table.add_row(
            entry.name,
            "learning" if algo.learning else "baseline",
            "-" if noise is None else f"{noise:g}",
            entry.description,
        )
    console.print(table)


@list_app.command("metrics")
def list_metrics() -> None:
    """Evaluation metrics (summary columns and MLflow statistics ``eval/<condition>/<name>``):
    unit, interval, where ``navbench evaluate`` shows them and what they mean."""
    from navbench.evaluation import metrics

    table = Table("name", "unit", "interval", "evaluate", "meaning", title="metrics")
    for m in metrics.METRICS:
        shown = f"{m.title} ({m.table})" if m.title else "-"
        table.add_row(m.name, m.unit or "-", m.interval, shown, m.meaning)
    console.print(table)
