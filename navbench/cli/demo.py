"""``navbench demo`` (one drawn episode) and ``navbench ui`` (the MLflow UI on the same store)."""

from __future__ import annotations

import contextlib
import os
from pathlib import Path
from typing import Annotated

import typer

from navbench.cli.app import OLD_OUT as OLD
from navbench.cli.app import app, console, fail


@app.command()
def demo(
    obstacles: Annotated[
        int, typer.Option(help="Number of cylinders (0 to the lattice's 400 sites).")
    ] = 150,
    seed: Annotated[int, typer.Option(help="Scenario seed.")] = 0,
    out: Annotated[Path, typer.Option(help="Where to write the PNG.")] = Path("runs/demo.png"),
) -> None:
    """Drive one episode with the reactive controller and draw it (map + speed profile)."""
    from navbench.reporting.demo import run_demo

    try:
        result = run_demo(obstacles=obstacles, seed=seed, out=out)
    except ValueError as error:
        raise fail(str(error)) from None
    console.print(
        f"{result.outcome} after {result.steps} steps ({result.time_s:g} s, "
        f"{result.path_length_m:.1f} m driven); picture: [bold]{result.picture}[/]"
    )


@app.command()
def ui(
    port: Annotated[int, typer.Option(help="Port on localhost.")] = 5000,
    tracking_uri: Annotated[str | None, typer.Option(help="Store to browse.")] = None,
    out: Annotated[
        Path, typer.Option("--runs", "--out", help=f"Folder of the local store{OLD}.")
    ] = Path("runs"),
) -> None:
    """Start the MLflow UI on the same store, bound to 127.0.0.1."""
    import sys

    from navbench.tracking import default_tracking_uri

    uri = tracking_uri or default_tracking_uri(out)
    from navbench.redaction import mask_uri

    console.print(f"MLflow UI for {mask_uri(uri)} at http://127.0.0.1:{port} (Ctrl-C to stop)")
    command = [
        sys.executable,
        "-m",
        "mlflow",
        "ui",
        "--backend-store-uri",
        uri,
        "--host",
        "127.0.0.1",
        "--port",
        str(port),
    ]
    if uri.startswith("sqlite:///"):
        command += ["--default-artifact-root", (out / "mlartifacts").resolve().as_uri()]
    env = {**os.environ, "PYTHONWARNINGS": "ignore"}  # MLflow's dependencies' deprecations
    raise typer.Exit(run_until_stopped(command, env))


def run_until_stopped(command: list[str], env: dict[str, str]) -> int:
    """Run ``command`` in a process group of its own until it ends or navbench gets Ctrl-C or
    SIGTERM; then stop the whole group (MLflow's UI starts a server of its own), so nothing
    is left behind. Returns the exit status (0 when stopped by the user)."""
    import signal
    import subprocess

    child = subprocess.Popen(command, env=env, start_new_session=True)

    def stop(signum: int, frame: object) -> None:
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, stop)
    try:
        return child.wait()
    except KeyboardInterrupt:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(child.pid, signal.SIGTERM)
        try:
            child.wait(timeout=10)
        except subprocess.TimeoutExpired:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(child.pid, signal.SIGKILL)
            child.wait()
        return 0
    finally:
        signal.signal(signal.SIGTERM, previous)
