"""The typer app, its sub-apps, the consoles and what every command shares: one-line errors
(exit code 2 for bad input), the spec-file and ``--set`` options."""

from __future__ import annotations

import contextlib
import re
from collections.abc import Iterator
from pathlib import Path
from typing import Annotated

import click
import typer
from rich.console import Console
from rich.markup import escape
from typer.core import TyperGroup

#: The order ``navbench --help`` lists the commands in: a user's workflow, not the alphabet.
COMMAND_ORDER = (
    "train",
    "evaluate",
    "render",
    "report",
    "export",
    "sweep",
    "spec",
    "list",
    "ui",
    "bench",
    "demo",
)


class WorkflowGroup(TyperGroup):
    """The top-level command group, listing its commands in :data:`COMMAND_ORDER` (any other
    after them, in the order they were added), their help's paragraphs reflowed
    (:func:`reflow_help`)."""

    def __init__(self, *args: object, **kwargs: object) -> None:
        super().__init__(*args, **kwargs)  # type: ignore[arg-type]
        reflow_help(self)

    def list_commands(self, ctx: typer.Context) -> list[str]:  # type: ignore[override]
        """The command names in workflow order."""
        names = super().list_commands(ctx)
        rank = {name: i for i, name in enumerate(COMMAND_ORDER)}
        return sorted(names, key=lambda name: rank.get(name, len(rank)))


#: A line that makes its paragraph keep its lines: a list item (``-``, ``*``, ``+``, ``1.``,
#: ``a)``) or an indented line (code, a continued item).
KEEP_LINES = re.compile(r"\s*([-*+]|\w[.)]|\d+[.)])\s|\s")


def reflow_help(command: click.Command) -> None:
    """Join the lines of each paragraph of ``command``'s help, and of every command under it,
    into one: typer's rich help keeps a docstring's line breaks after its first paragraph,
    which break a terminal's lines raggedly at any other width. A paragraph that starts with
    click's ``\\b`` (keep as written) or holds a list or indented lines keeps its lines."""
    if command.help:
        command.help = "\n\n".join(
            p
            if p.startswith("\b") or any(KEEP_LINES.match(line) for line in p.splitlines())
            else " ".join(line.strip() for line in p.splitlines())
            for p in command.help.split("\n\n")
        )
    for sub in getattr(command, "commands", {}).values():
        reflow_help(sub)


app = typer.Typer(
    name="navbench",
    cls=WorkflowGroup,
    help="Train, evaluate, tune and compare deep-RL agents for indoor robot navigation.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
list_app = typer.Typer(help="List what is registered (alone: everything).")
bench_app = typer.Typer(help="Measure throughput (medians of repeated runs).", no_args_is_help=True)
app.add_typer(list_app, name="list")
app.add_typer(bench_app, name="bench")
spec_app = typer.Typer(help="Show, check or describe run specs.", no_args_is_help=True)
app.add_typer(spec_app, name="spec")

console = Console(soft_wrap=True)
#: Help text of ``--out`` where ``--runs`` (the store folder, as on evaluate and report) is
#: the name now.
OLD_OUT = "; --out: its old spelling, kept for this release"
errors = Console(stderr=True, soft_wrap=True)


#: The exit status of a command stopped when asked (Ctrl-C, SIGTERM) before its end: 128 +
#: SIGINT, as shells expect.
INTERRUPTED = 130


def fail(message: str, code: int = 2) -> typer.Exit:
    """Print one error line to stderr and return the Exit to raise (exit code 2 = bad input);
    the message is printed as it is (a row label's ``[1a2b3c4d]`` is no markup tag)."""
    errors.print(f"[bold red]error:[/] {escape(message)}", highlight=False)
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


@app.callback(invoke_without_command=True)
def main(
    ctx: typer.Context,
    version: Annotated[bool, typer.Option("--version", help="Print the version and exit.")] = False,
) -> None:
    """navbench: DDPG, DL-DDPG, TD3, SAC and plugins for indoor robot navigation, in MLflow."""
    if version:
        from navbench import __version__
        from navbench.agents.policy import POLICY_FORMAT
        from navbench.training.checkpoints import TRAINER_FORMAT

        formats = f"files: {POLICY_FORMAT}, {TRAINER_FORMAT}"
        console.print(f"navbench {__version__} ({formats})", highlight=False)
        raise typer.Exit()
    if ctx.invoked_subcommand is None:  # bare `navbench`: the help, as a successful call
        console.print(ctx.get_help())
        raise typer.Exit()


SpecFile = Annotated[
    Path | None, typer.Argument(help="YAML or TOML spec file (default: built-in defaults).")
]
SetOption = Annotated[
    list[str] | None,
    typer.Option("--set", help="Override a field: section.field=value (repeatable)."),
]


@contextlib.contextmanager
def bad_input() -> Iterator[None]:
    """Turn spec, tracking and parameter errors into a few lines on stderr and exit code 2."""
    from navbench.spec import SpecError
    from navbench.tracking import TrackingError, is_unreachable

    try:
        yield
    except SpecError as error:
        for line in error.lines:
            errors.print(f"[bold red]error:[/] {escape(line)}", highlight=False)
        raise typer.Exit(2) from None
    except (TrackingError, ValueError, KeyError) as error:
        message = error.args[0] if isinstance(error, KeyError) and error.args else error
        raise fail(str(message)) from None
    except Exception as error:  # the MLflow client gave up on a server that went away
        if not is_unreachable(error):
            raise
        request = str(error).split(" with ")[0]  # "API request to URL failed"
        raise fail(f"tracking: the MLflow server stopped answering ({request})") from None
