"""The ``navbench`` command line: parse, call the library, print with rich.

One thin module per command (:mod:`.train`, :mod:`.evaluate`, :mod:`.sweep`, :mod:`.report`,
:mod:`.spec`, :mod:`.lists`, :mod:`.bench`, :mod:`.demo`) on the app of :mod:`.app`. Heavy
libraries (torch, mlflow, gymnasium, matplotlib) are imported inside the commands, so
``navbench --help`` starts fast.
"""

from navbench.cli import bench, demo, evaluate, lists, report, spec, sweep, train
from navbench.cli.app import app

__all__ = ["app", "bench", "demo", "evaluate", "lists", "report", "spec", "sweep", "train"]

if __name__ == "__main__":
    app()
