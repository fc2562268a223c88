"""The ``navbench`` command line: parse, call the library, print with rich.

One thin module per command (:mod:`.train`, :mod:`.evaluate`, :mod:`.sweep`, :mod:`.report`,
:mod:`.spec`, :mod:`.lists`, :mod:`.bench`, :mod:`.demo`) on the app of :mod:`.app`. Heavy
libraries (torch, mlflow, gymnasium, matplotlib) are imported inside the commands, so
``navbench --help`` starts fast.
"""

import sys
import warnings
from pathlib import Path
from typing import Any

from navbench.cli import bench, demo, evaluate, export, lists, render, report, spec, sweep, train
from navbench.cli.app import app

__all__ = [
    "app",
    "bench",
    "demo",
    "evaluate",
    "export",
    "lists",
    "main",
    "render",
    "report",
    "spec",
    "sweep",
    "train",
]


def main() -> None:
    """The ``navbench`` command: the typer app, with a usage mistake (an unknown option or
    command, a value out of range) told in one line and exit code 2, as every other bad input
    is; Ctrl-C outside a training exits 130."""
    _navbench_warnings_in_one_line()
    try:
        code = app(standalone_mode=False)  # a typer.Exit comes back as its exit code
    except KeyboardInterrupt:
        print("stopped (Ctrl-C)", file=sys.stderr)  # before a command ran (typer's own: 130)
        sys.exit(130)
    except Exception as error:
        kind = click_error_kind(error)
        if kind is None:
            raise
        if kind == "UsageError":
            ctx = getattr(error, "ctx", None)
            where = f"{ctx.command_path}: " if ctx is not None else ""
            message = error.format_message()  # type: ignore[attr-defined]
            print(f"error: {where}{message} (see --help)", file=sys.stderr)
            sys.exit(2)
        error.show()  # type: ignore[attr-defined]
        sys.exit(error.exit_code)  # type: ignore[attr-defined]
    sys.exit(code if isinstance(code, int) else 0)


#: The click errors ``main`` tells apart, most specific first: typer raises click's own or,
#: from typer 0.16 on, those of the click it vendors, so they are known by name, not imported.
CLICK_ERRORS = ("NoArgsIsHelpError", "UsageError", "ClickException")


def click_error_kind(error: BaseException) -> str | None:
    """Which of :data:`CLICK_ERRORS` ``error`` is (the first its class derives from), or None
    for any other exception."""
    names = {cls.__name__ for cls in type(error).__mro__}
    return next((kind for kind in CLICK_ERRORS if kind in names), None)


def _navbench_warnings_in_one_line() -> None:
    """Show navbench's own warnings (a map's ignored yaw, a plugin that shadows a name) as one
    ``warning:`` line on stderr, not Python's form with the category and the source line;
    any other warning as Python shows it."""
    shown, package = warnings.showwarning, Path(__file__).resolve().parents[1]

    def show(message: Any, category: Any, filename: str, lineno: int, *rest: Any) -> None:
        ours = Path(filename).resolve().is_relative_to(package)
        if ours and issubclass(category, UserWarning):
            print(f"warning: {message}", file=sys.stderr)
        else:
            shown(message, category, filename, lineno, *rest)

    warnings.showwarning = show


if __name__ == "__main__":
    main()
