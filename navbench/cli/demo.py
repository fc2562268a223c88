"""``navbench demo`` (one drawn episode) and ``navbench ui`` (the MLflow UI on the same store)."""

from __future__ import annotations

import contextlib
import os
import subprocess
from pathlib import Path
from typing import Annotated

import typer

from navbench.cli.app import OLD_OUT as OLD
from navbench.cli.app import app, console, fail
from navbench.serving import ServerError, port_in_use, run_until_stopped, wait_until_answering


@app.command()
def demo(
    obstacles: Annotated[
        int, typer.Option(help="Number of cylinders (0 to the lattice's 400 sites).")
    ] = 150,
    seed: Annotated[int, typer.Option(help="Scenario seed.")] = 0,
    out: Annotated[Path, typer.Option(help="Where to write the PNG.")] = Path("runs/demo.png"),
) -> None:
    """Drive one episode with the reactive controller and draw it (map + speed profile)."""
    from navbench.atomic import check_writable_file
    from navbench.reporting.demo import run_demo

    try:
        check_writable_file(out, "--out")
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

    from navbench.redaction import mask_uri
    from navbench.tracking import default_tracking_uri

    uri = tracking_uri or default_tracking_uri(out)
    url = f"http://127.0.0.1:{port}"
    if port_in_use(port):
        raise fail(f"--port: {url} is in use already; pick a free port with --port")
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
    where = mask_uri(uri)

    def ready(child: subprocess.Popen[bytes]) -> None:
        starting = f"starting the MLflow UI for {where} on {url} ..."
        if not console.is_terminal:
            console.print(starting, highlight=False)
        with console.status(starting) if console.is_terminal else contextlib.nullcontext():
            try:
                wait_until_answering(url, child)
            except ServerError as error:
                raise fail(f"ui: the MLflow UI {error}", code=1) from None
        console.print(f"MLflow UI for {where} at {url} (Ctrl-C to stop)", highlight=False)

    raise typer.Exit(run_until_stopped(command, env, ready))
