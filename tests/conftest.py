"""What every test shares: no ambient MLflow server, no launch folder searched for maps from an
earlier test, and the CLI invoked as a user would."""

import pytest
from typer.testing import CliRunner


@pytest.fixture(autouse=True)
def _no_ambient_tracking(monkeypatch):
    """A tracking server set in the shell must not receive the tests' runs."""
    monkeypatch.delenv("MLFLOW_TRACKING_URI", raising=False)


@pytest.fixture(autouse=True)
def _no_searched_launch_folders(monkeypatch):
    """A run loaded by one test adds its launch folder to the process's map search path;
    the next test starts without it."""
    from navbench.envs.mapworld import launch_folder

    monkeypatch.setattr(launch_folder, "_SEARCHED", [])
    monkeypatch.setattr(launch_folder, "_CHECKED", set())


def invoke_ok(*args) -> str:
    """Run ``navbench ARGS`` in-process; assert it exits 0; returns its output."""
    from navbench.cli import app

    result = CliRunner().invoke(app, [str(a) for a in args])
    assert result.exit_code == 0, result.output
    return result.output
