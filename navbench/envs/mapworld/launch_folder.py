"""Relative map and stations entries, found again from another folder.

A run trained on ``--map maps/room.yaml`` keeps the entry as written everywhere (its
parameters, labels, policies and exports: a sweep's trials match across checkouts, report rows
do not split by folder, no home path is recorded in them), and records the folder the entry
was found from: as policy and checkpoint metadata (``launch_dir``) and as the training run's
tag :data:`LAUNCH_DIR_TAG`. Loading such a run, policy or checkpoint (to evaluate, export,
render, resume or report it) adds that folder to this process's search path
(:func:`search_also`): a relative entry the working folder lacks is then read from there
(:func:`located`). The working folder comes first, so a file there is read whatever a run
recorded; the search path lasts for the process, the latest loaded folder first, and serves
every relative entry (a ``--maps`` entry missing here too). A command loads one run; a Python
session that loads several runs whose folders hold different files of one relative name
should give absolute paths.
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path
from typing import Any

#: The folder a training run with relative map or stations entries found them from.
LAUNCH_DIR_TAG = "navbench.launch_dir"

#: The key of that folder in policy files and trainer checkpoints.
LAUNCH_DIR_KEY = "launch_dir"

#: The world parameters that hold file paths, read relative to the working folder.
PATH_PARAMS = ("map", "stations")

#: The recorded launch folders of what this process loaded, the latest first.
_SEARCHED: list[Path] = []
#: The (entry, folder) pairs already compared with the working folder's file (once a process).
_CHECKED: set[tuple[str, str]] = set()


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


def search_also(folder: str | None) -> None:
    """Read relative map and stations entries that the working folder lacks from ``folder``
    too (a recorded launch folder; None: nothing), before the folders added earlier."""
    if folder is None:
        return
    path = Path(folder)
    if path in _SEARCHED:
        _SEARCHED.remove(path)
    _SEARCHED.insert(0, path)


def searched() -> list[Path]:
    """The folders :func:`located` looks in after the working folder, in its order."""
    return list(_SEARCHED)


def located(entry: str) -> Path:
    """The file a relative (or absolute) map or stations ``entry`` names: from the working
    folder where it is there, else from the first :func:`searched` folder that holds it, else
    as written (its reader names it missing)."""
    path = Path(entry)
    if path.is_absolute():
        return path
    if path.exists():
        _warn_if_shadowing(path)
        return path
    for folder in _SEARCHED:
        if (folder / path).exists():
            return folder / path
    return path


def _warn_if_shadowing(path: Path) -> None:
    """A ``UserWarning`` where a searched launch folder holds another file of this relative
    name: the run plays on the working folder's file (each pair compared once a process)."""
    for folder in _SEARCHED:
        there = folder / path
        key = (str(path), str(folder))
        if key in _CHECKED or not there.exists() or there.resolve() == path.resolve():
            continue
        _CHECKED.add(key)
        if _same_files(path, there):
            continue
        warnings.warn(
            f"{path}: read from the working folder, which holds another file of that name "
            f"than the run's folder {folder}; run from there (or give {there}) to play the "
            "run's own",
            UserWarning,
            stacklevel=2,
        )


def _same_files(a: Path, b: Path) -> bool:
    """Whether two map (or stations) YAML files are the same, with the image each names."""
    import yaml

    try:
        if a.read_bytes() != b.read_bytes():
            return False
        data = yaml.safe_load(a.read_text())
    except (OSError, yaml.YAMLError):
        return False  # a file that does not read is not known to be the same
    image = data.get("image") if isinstance(data, dict) else None  # a stations file: a list
    if not isinstance(image, str):
        return True
    try:
        return (a.parent / image).read_bytes() == (b.parent / image).read_bytes()
    except OSError:
        return False


def launch_folder(params: dict[str, Any]) -> str | None:
    """The folder (absolute) from which ``params``' relative entries are read now -- the
    working folder, or the searched folder a resumed run found them in -- for a later load
    from elsewhere to find them again; None where they hold no relative entry."""
    entries = relative_entries(params)
    if not entries:
        return None
    for folder in [Path.cwd(), *_SEARCHED]:
        if all((folder / e).exists() for e in entries):
            return str(folder.resolve())
    return os.getcwd()
