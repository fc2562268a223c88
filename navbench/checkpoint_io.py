"""navbench's torch files, read and written safely: ``torch.save`` of plain containers,
tensors and numbers, written atomically and read back with ``torch.load(weights_only=True)``,
so loading never unpickles code. numpy arrays are stored as tensors tagged
``{"__numpy__": tensor}`` and come back as arrays. Policy files
(:mod:`navbench.agents.policy`) and trainer checkpoints (:mod:`navbench.training.checkpoints`)
are such files."""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

import numpy as np
import torch

from navbench.atomic import atomic_write_bytes

_NUMPY = "__numpy__"


def _pack(obj: Any) -> Any:
    if isinstance(obj, np.ndarray):
        return {_NUMPY: torch.from_numpy(np.ascontiguousarray(obj).copy())}
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, dict):
        return {k: _pack(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        packed = [_pack(v) for v in obj]
        return packed if isinstance(obj, list) else tuple(packed)
    return obj


def _unpack(obj: Any) -> Any:
    if isinstance(obj, dict):
        if set(obj) == {_NUMPY}:
            return obj[_NUMPY].numpy()
        return {k: _unpack(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_unpack(v) for v in obj]
    if isinstance(obj, tuple):
        return tuple(_unpack(v) for v in obj)
    return obj


def save_checkpoint(path: str | Path, state: dict[str, Any]) -> Path:
    """Write ``state`` to ``path`` atomically (temp file + rename); returns the path."""
    buffer = io.BytesIO()
    torch.save(_pack(state), buffer)
    return atomic_write_bytes(path, buffer.getvalue())


def load_checkpoint(path: str | Path) -> dict[str, Any]:
    """Read a file written by :func:`save_checkpoint` (``weights_only=True``); ``ValueError``
    in one line for another file (an export of a policy, which navbench does not run, named
    as such)."""
    export = export_kind(Path(path))
    if export is not None:
        raise ValueError(
            f"{path}: {export}, an export that navbench does not run; give the navbench"
            " policy file (.pt) it was exported from"
        )
    try:
        state = torch.load(Path(path), map_location="cpu", weights_only=True)
    except FileNotFoundError:
        raise
    except Exception as error:
        # one line, never torch's advice to load with weights_only=False (that would run code)
        why = "it would run code to load" if "GLOBAL" in str(error) else "unreadable"
        raise ValueError(
            f"{path}: not a navbench policy or checkpoint ({why}); nothing in it was run"
        ) from None
    if not isinstance(state, dict):
        raise ValueError(f"{path}: not a navbench policy or checkpoint (no navbench format)")
    return _unpack(state)


def export_kind(path: Path) -> str | None:
    """What export ``path`` is (``a TorchScript module``: a zip archive with TorchScript's
    code; ``an ONNX model``: a ``.onnx`` file), or None for any other file."""
    import zipfile

    if path.suffix.lower() == ".onnx" and path.is_file():
        return "an ONNX model"
    try:
        with zipfile.ZipFile(path) as archive:
            names = archive.namelist()
    except (OSError, zipfile.BadZipFile):
        return None
    scripted = any(n.split("/", 1)[-1].startswith(("code/", "constants.pkl")) for n in names)
    return "a TorchScript module" if scripted else None
