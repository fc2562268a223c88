"""What every test shares: no ambient MLflow server, and the CLI invoked as a user would."""

import pytest
from typer.testing import CliRunner


@pytest.fixture(autouse=True)
def _no_ambient_tracking(monkeypatch):
    """A tracking server set in the shell must not receive the tests' runs."""
    monkeypatch.delenv("MLFLOW_TRACKING_URI", raising=False)


def invoke_ok(*args) -> str:
    """Run ``navbench ARGS`` in-process; assert it exits 0; returns its output."""
    from navbench.cli import app

    result = CliRunner().invoke(app, [str(a) for a in args])
    assert result.exit_code == 0, result.output
    return result.output
