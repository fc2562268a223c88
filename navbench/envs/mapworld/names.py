"""What a map is called in condition keys, tables and tags, and which map a name stood for.

Tables name a map by its file or, for a ``map.yaml`` (ROS ``map_saver``'s name for every
map), by its folder (:func:`map_label`). Two buildings can still share a name
(``siteA/east-wing/map.yaml``, ``siteB/east-wing/map.yaml``), so a run is tagged with each
map's fingerprint (:meth:`~navbench.envs.mapworld.occupancy.OccupancyMap.fingerprint`) and
the file read for it under :data:`MAP_TAG` and its name (:func:`fingerprint_tags`): by its
training, and by each evaluation it is evaluated in.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

#: The stem ROS ``map_saver`` gives a map by default: such a file is named by its folder.
SAVED_MAP_NAME = "map"
#: A run's tag prefix (then a map's name): ``"<fingerprint> <file>"`` of the map it played
#: under that name (the latest; a training run's, its training map's at first).
MAP_TAG = "navbench.map/"


def map_label(entry: str) -> str:
    """The name of a map in condition keys and tables: a packaged map's name, else the YAML
    file's stem (``maps/office.yaml`` -> ``office``) -- or, for a file named ``map.yaml`` (ROS
    ``map_saver``'s default name, so one per building), the folder the entry names
    (``buildings/office/map.yaml`` -> ``office``; a bare ``map.yaml``: ``map``) -- with
    characters other than letters, digits, ``_``, ``.`` and ``-`` as ``_``."""
    name = entry
    if entry.endswith((".yaml", ".yml")):
        path = Path(entry)
        name = path.stem
        if name == SAVED_MAP_NAME and path.parent.name not in ("", ".", ".."):
            name = path.parent.name  # as written: the same wherever the command runs
    return _key_safe(name)


def legacy_map_label(entry: str) -> str:
    """The name a map had before a ``map.yaml`` was named by its folder (navbench 0.3.0 until
    2026-12-25): the YAML file's stem, so every ``map.yaml`` was ``map``. Evaluations logged
    then keep it; it still finds its file (:func:`map_entry`)."""
    return _key_safe(Path(entry).stem if entry.endswith((".yaml", ".yml")) else entry)


def legacy_renames(maps: Any) -> dict[str, str]:
    """The names evaluations logged before 2026-12-25 gave ``maps`` (a world's ``map``
    parameter) where today's differ, each to today's (``{"map": "east-wing"}`` for
    ``buildings/east-wing/map.yaml``); a legacy name two entries shared is left out (which
    one it meant is unknown)."""
    entries = [maps] if isinstance(maps, str) else list(maps or ())
    legacy = [legacy_map_label(str(e)) for e in entries]
    return {
        old: map_label(str(entry))
        for old, entry in zip(legacy, entries, strict=True)
        if legacy.count(old) == 1 and old != map_label(str(entry))
    }


def _key_safe(name: str) -> str:
    """``name`` with characters other than letters, digits, ``_``, ``.`` and ``-`` as ``_``
    (what a condition key may hold)."""
    return re.sub(r"[^A-Za-z0-9_.-]", "_", name)


def fingerprint_tags(maps: Any) -> dict[str, str]:
    """The :data:`MAP_TAG` tags of ``maps`` (a map world's ``map`` parameter: one entry or a
    list): each map's :func:`map_identity`, by name; ``MapError`` for a map that cannot be
    read."""
    entries = [maps] if isinstance(maps, str) else list(maps or ())
    return {MAP_TAG + map_label(str(e)): " ".join(map_identity(str(e))) for e in entries}


def map_identity(entry: str) -> tuple[str, str]:
    """The fingerprint of the map ``entry`` names and the absolute path of the file read for
    it (a relative entry is read from the working folder, else a loaded run's launch folder);
    ``MapError`` for a map that cannot be read."""
    from navbench.envs.mapworld.config import occupancy_of

    occupancy = occupancy_of(entry)
    return occupancy.fingerprint(), str(Path(occupancy.source).resolve())


def tagged_maps(tags: dict[str, str]) -> dict[str, tuple[str, str]]:
    """A run's ``(fingerprint, file)`` by map name, from its :data:`MAP_TAG` tags (the file
    ``""`` in the tags of the first day's, which held the fingerprint alone)."""
    found = {}
    for key, value in tags.items():
        if key.startswith(MAP_TAG):
            fingerprint, _, file = value.partition(" ")
            found[key.removeprefix(MAP_TAG)] = (fingerprint, file)
    return found
