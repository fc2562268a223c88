"""Relative map and stations entries, found again from another folder.

A run trained on ``--map maps/room.yaml`` keeps the entry as written (a sweep's trials match
across checkouts, report rows do not split by folder, exports carry no home paths), and
records the folder it was launched in: as policy and checkpoint metadata (``launch_dir``) and
as the training run's tag :data:`LAUNCH_DIR_TAG`. Evaluating, exporting, rendering or resuming
it from elsewhere, :func:`found_from` looks for each relative entry that the working folder
lacks in that launch folder.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

#: The folder a training run with relative map or stations entries was launched in.
LAUNCH_DIR_TAG = "navbench.launch_dir"

#: The key of that folder in policy files and trainer checkpoints.
LAUNCH_DIR_KEY = "launch_dir"

#: The world parameters that hold file paths, read relative to the working folder.
PATH_PARAMS = ("map", "stations")


def relative_entries(params: dict[str, Any]) -> list[str]:
    """The entries of ``params``' ``map`` (one entry or several) and ``stations`` that are
    relative paths, not packaged map names; empty for other worlds."""
    from navbench.envs.mapworld.config import PACKAGED_MAPS

    entries: list[str] = []
    for key in PATH_PARAMS:
        value = params.get(key)
        for entry in [value] if isinstance(value, str) else list(value or ()):
            if entry not in PACKAGED_MAPS and not Path(entry).is_absolute():
                entries.append(entry)
    return entries


def launch_folder(params: dict[str, Any]) -> str | None:
    """The working folder (absolute) where ``params`` hold a relative entry that a later
    load from elsewhere must find again; None where they hold none (nothing is recorded)."""
    return os.getcwd() if relative_entries(params) else None


def found_from(params: dict[str, Any], folder: str | None) -> dict[str, Any]:
    """``params`` with each relative ``map``/``stations`` entry that the working folder lacks
    but ``folder`` (a recorded launch folder) holds given as its path there; the others,
    and every entry where ``folder`` is None, as they are (a missing file is then named by
    the map's own error)."""
    if folder is None or not relative_entries(params):
        return params
    relative = set(relative_entries(params))

    def found(entry: str) -> str:
        there = Path(folder) / entry
        if entry in relative and not Path(entry).exists() and there.exists():
            return str(there)
        return entry

    out = dict(params)
    for key in PATH_PARAMS:
        value = params.get(key)
        if isinstance(value, str):
            out[key] = found(value)
        elif value is not None:
            out[key] = type(value)(found(e) for e in value)
    return out
