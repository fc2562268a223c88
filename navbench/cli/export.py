"""``navbench export``: a trained policy as a stand-alone ONNX or TorchScript model."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from navbench.cli.app import app, console, fail


@app.command()
def export(
    target: Annotated[
        str,
        typer.Argument(
            metavar="POLICY",
            help="A policy file, trainer checkpoint, training run id, 'latest' or "
            "'latest:<run name>'.",
        ),
    ],
    format_: Annotated[
        str | None,
        typer.Option(
            "--format",
            help="onnx (ONNX Runtime) or torchscript (default: torchscript for an --out ending "
            ".pt or .pth, else onnx).",
        ),
    ] = None,
    out: Annotated[
        Path | None, typer.Option(help="File to write (default: runs/export/<algo>.onnx|.pt).")
    ] = None,
    seed: Annotated[
        int | None, typer.Option(help="Which seed of a run or checkpoint (default: its first).")
    ] = None,
    tracking_uri: Annotated[str | None, typer.Option(help="MLflow store of a run.")] = None,
    runs: Annotated[Path, typer.Option("--runs", help="Folder of the local store.")] = Path("runs"),
) -> None:
    """Export a policy's deterministic actor (obs (batch, n_rays + 4) -> action (batch, 2))
    with its metadata, checked against the policy on 10 000 observations of real episodes."""
    from navbench.atomic import check_writable_file
    from navbench.deploy.export import ExportError, export_format, export_policy, target_policy

    try:
        format_ = export_format(format_, out)
        suffix = ".onnx" if format_ == "onnx" else ".pt"
        policy, source = target_policy(target, seed, tracking_uri, runs)
        path = out or runs / "export" / f"{policy.algo}{suffix}"
        try:  # a folder in the way of the default path too: the fix is a file name for --out
            check_writable_file(path, "--out", "--out" if out is not None else "--runs")
        except ValueError as error:
            raise ExportError(str(error)) from None
        with console.status(f"exporting and checking {policy.algo} as {format_}"):
            result = export_policy(policy, path, format_, source)
    except ExportError as error:
        raise fail(str(error)) from None
    console.print(
        f"{result.format}: [bold]{result.path}[/] (matches the policy within "
        f"{result.max_abs_diff:.1e} on {result.checked} observations)"
    )
