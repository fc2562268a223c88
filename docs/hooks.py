"""MkDocs hook: the reference pages' tables, generated from the code at build time.

A page holds a marker comment where a table goes (``<!-- navbench:cli -->``,
``<!-- navbench:spec -->``, ``<!-- navbench:metrics -->``, ``<!-- navbench:registries -->``);
this hook replaces it with Markdown made from what the code declares: the typer app's commands
and options, the run spec's fields (its pydantic schema and each algorithm's config), the
metric declarations and the registries. Nothing there is written by hand.
"""

from __future__ import annotations

import re
from typing import Any

MARKER = re.compile(r"<!-- navbench:([a-z]+) -->")


def on_page_markdown(markdown: str, **_: Any) -> str:
    """The page with each marker replaced by its generated Markdown."""
    return MARKER.sub(lambda m: RENDERERS[m.group(1)](), markdown)


def _cell(text: Any) -> str:
    """A value as one Markdown table cell."""
    return " ".join(str(text).split()).replace("|", "\\|")


def cli_reference() -> str:
    """Every ``navbench`` command (groups' subcommands under them): its help, usage, arguments
    and options with their types, defaults and help, from the typer app."""
    import typer

    from navbench.cli import app

    root = typer.main.get_command(app)
    context = type(root).context_class  # typer's own click
    out: list[str] = []

    def walk(command: Any, path: list[str]) -> None:
        name = " ".join(path)
        if hasattr(command, "commands"):  # a group
            ctx = context(command, info_name=path[-1])
            if len(path) > 1:
                out.extend([f"## `{name}`", "", (command.help or "").strip(), ""])
            for sub in command.list_commands(ctx):
                walk(command.commands[sub], [*path, sub])
            return
        ctx = context(command, info_name=path[-1])
        level = "###" if len(path) > 2 else "##"
        pieces = " ".join(
            p.name.upper() if p.required else f"[{p.name.upper()}]" for p in _arguments(command)
        )
        out.extend([f"{level} `{name}`", "", (command.help or "").strip(), ""])
        out.extend(["```text", f"{name} [OPTIONS] {pieces}".rstrip(), "```", ""])
        rows = [_option_row(p) for p in command.params if not getattr(p, "hidden", False)]
        if rows:
            out.extend(["| argument or option | default | meaning |", "|---|---|---|"])
            out.extend(rows)
            out.append("")

    walk(root, ["navbench"])
    return "\n".join(out)


def _arguments(command: Any) -> list[Any]:
    return [p for p in command.params if p.param_type_name == "argument"]


def _option_row(param: Any) -> str:
    if param.param_type_name == "argument":
        names = param.name.upper()
    else:
        names = ", ".join(f"`{o}`" for o in [*param.opts, *param.secondary_opts])
    default = "" if param.default in (None, (), []) or callable(param.default) else param.default
    helped = getattr(param, "help", "") or ""
    return f"| {names} | {_cell(default)} | {_cell(helped)} |"


def spec_reference() -> str:
    """The run spec's sections and fields (type, default, meaning), then the keys of
    navbench's other worlds and each learning algorithm's hyperparameters as its ``algo:``
    section names them."""
    from navbench.agents import ALGOS
    from navbench.envs.registration import NAMESPACE, WORLDS
    from navbench.spec import EnvSection
    from navbench.spec.fields import algo_fields, spec_fields, world_fields

    out: list[str] = []
    for section, rows in spec_fields().items():
        if section == "algo":
            rows = [r for r in rows if r.key in ("name", "preset")]
        out.extend([f"## `{section}:`", "", *_field_table(rows), ""])
    out.extend(["## `env:` of each other world", ""])
    out.extend(
        [
            "The keys navbench's other worlds take, with the values a spec naming one starts"
            " from (`navbench spec schema --fields --env NAME` prints the same).",
            "",
        ]
    )
    for world in WORLDS:
        name = f"{NAMESPACE}/{world}"
        if name == EnvSection.model_fields["name"].default:
            continue
        out.extend([f"### `{name}`", "", *_field_table(world_fields(name)), ""])
    out.extend(["## `algo:` of each algorithm", ""])
    for entry in ALGOS:
        rows = algo_fields(entry.name)
        if not rows:
            continue
        out.extend([f"### `{entry.name}`", "", _cell(entry.description), ""])
        out.extend([*_field_table(rows), ""])
    return "\n".join(out)


def _field_table(rows: Any) -> list[str]:
    """Spec field rows as a Markdown table: key, type, default, meaning."""
    head = ["| key | type | default | meaning |", "|---|---|---|---|"]
    return head + [
        f"| `{r.key}` | {_cell(r.type)} | {_cell(r.default)} | {_cell(r.meaning)} |" for r in rows
    ]


def metrics_reference() -> str:
    """Every registered metric: its column, unit, interval, where it is shown, and meaning."""
    from navbench.evaluation.metrics import METRICS

    out = [
        "| metric (column) | unit | interval | evaluate's table | report column | meaning |",
        "|---|---|---|---|---|---|",
    ]
    for m in METRICS:
        shown = f"{m.table}: {m.title}" if m.title else "-"
        out.append(
            f"| `{m.name}` | {_cell(m.unit or '-')} | {_cell(m.interval)} | {_cell(shown)} | "
            f"{_cell(m.report or '-')} | {_cell(m.meaning)} |"
        )
    return "\n".join(out) + "\n"


def registries_reference() -> str:
    """The registered algorithms and worlds, as ``navbench list`` shows them."""
    from navbench.agents import ALGOS
    from navbench.envs import ENVS

    out = ["## Algorithms", "", "| name | learns | description |", "|---|---|---|"]
    for e in ALGOS:
        learns = "yes" if e.value.learning else "no (baseline)"
        out.append(f"| `{e.name}` | {learns} | {_cell(e.description)} |")
    out += ["", "## Worlds", "", "| id | description |", "|---|---|"]
    out += [f"| `{e.name}` | {_cell(e.description)} |" for e in ENVS]
    return "\n".join(out) + "\n"


RENDERERS = {
    "cli": cli_reference,
    "spec": spec_reference,
    "metrics": metrics_reference,
    "registries": registries_reference,
}
