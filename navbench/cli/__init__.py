"""The ``navbench`` command line: parse, call the library, print with rich.

One thin module per command (:mod:`.train`, :mod:`.evaluate`, :mod:`.sweep`, :mod:`.report`,
:mod:`.spec`, :mod:`.lists`, :mod:`.bench`, :mod:`.demo`) on the app of :mod:`.app`. Heavy
libraries (torch, mlflow, gymnasium, matplotlib) are imported inside the commands, so
``navbench --help`` starts fast.
"""

import sys

from navbench.cli import bench, demo, evaluate, lists, report, spec, sweep, train
from navbench.cli.app import app

__all__ = ["app", "bench", "demo", "evaluate", "lists", "main", "report", "spec", "sweep", "train"]


def main() -> None:
    """The ``navbench`` command: the typer app, with a usage mistake (an unknown option or
    command, a value out of range) told in one line and exit code 2, as every other bad input
    is; Ctrl-C outside a training exits 130."""
    try:
        from typer._click import exceptions as clicks  # typer >= 0.16 vendors click
    except ImportError:  # pragma: no cover - older typer, which uses click itself
        from click import exceptions as clicks  # type: ignore[no-redef]

    try:
        code = app(standalone_mode=False)  # a typer.Exit comes back as its exit code
    except clicks.NoArgsIsHelpError as error:
        error.show()
        sys.exit(error.exit_code)
    except clicks.UsageError as error:
        where = f"{error.ctx.command_path}: " if error.ctx is not None else ""
        print(f"error: {where}{error.format_message()} (see --help)", file=sys.stderr)
        sys.exit(2)
    except clicks.ClickException as error:
        error.show()
        sys.exit(error.exit_code)
    except KeyboardInterrupt:
        sys.exit(130)
    sys.exit(code if isinstance(code, int) else 0)


if __name__ == "__main__":
    main()
