"""Which map a map's name stood for in an evaluation, so that two files of one name are never
scored as one map.

Tables name a map by its file or, for a ``map.yaml``, its folder
(:func:`~navbench.evaluation.conditions.map_label`); two buildings can still share a name
(``siteA/east-wing/map.yaml``, ``siteB/east-wing/map.yaml``). An evaluation tags the run it
logs to with each map's fingerprint (:meth:`~navbench.envs.mapworld.occupancy.OccupancyMap.
fingerprint`: the cells, resolution and origin) under :data:`MAP_TAG` and the name; a run's
evaluation on another map of a name it already knows (trained on, or evaluated on) is refused
before it plays, and the report says where rows' maps of one name differ.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from navbench.evaluation.conditions import Condition, map_entry

#: A run's tag prefix (then a map's name): the fingerprint of the map evaluated under that name.
MAP_TAG = "navbench.map/"


def map_fingerprints(env_params: dict[str, Any], conds: Iterable[Condition]) -> dict[str, str]:
    """The fingerprint of each map the conditions play, by name (``env_params``' ``map`` holds
    their entries); empty for a world without maps."""
    from navbench.envs.mapworld.config import occupancy_of

    prints: dict[str, str] = {}
    for cond in conds:
        if cond.map and cond.map not in prints:
            entry = map_entry(env_params.get("map"), cond.map)
            prints[cond.map] = occupancy_of(entry).fingerprint()
    return prints


def check_same_maps(
    tags: Mapping[str, str], trained: Any, env_params: dict[str, Any], prints: dict[str, str]
) -> None:
    """``ValueError`` naming ``--maps`` where a map about to be evaluated has the name of
    another map the run knows: one it was evaluated on (its ``tags``) or trained on
    (``trained``, its world's ``map`` parameter; a file that cannot be read is not compared)."""
    for label, fingerprint in prints.items():
        known, how = _trained_fingerprint(trained, label), "trained on"
        if known is None:
            known, how = tags.get(MAP_TAG + label), "was evaluated on"
        if known is not None and known != fingerprint:
            entry = map_entry(env_params.get("map"), label)
            raise ValueError(
                f"--maps: {entry} is named {label} in tables, as another map this run {how};"
                " rename its file (a map.yaml: its folder) to keep their results apart"
            )


def _trained_fingerprint(trained: Any, label: str) -> str | None:
    """The fingerprint of the training map named ``label`` (None: none, or unreadable)."""
    from navbench.envs.mapworld.config import occupancy_of
    from navbench.envs.mapworld.occupancy import MapError

    if not trained:
        return None
    try:
        return occupancy_of(map_entry(trained, label)).fingerprint()
    except (ValueError, MapError):
        return None


def fingerprint_tags(prints: dict[str, str]) -> dict[str, str]:
    """The tags that record ``prints`` (name -> fingerprint) on a run."""
    return {MAP_TAG + label: fingerprint for label, fingerprint in prints.items()}


def tagged_fingerprints(tags: Mapping[str, str]) -> dict[str, str]:
    """A run's map fingerprints by name, from its :data:`MAP_TAG` tags."""
    return {k.removeprefix(MAP_TAG): v for k, v in tags.items() if k.startswith(MAP_TAG)}


def differing_maps(rows: Sequence[tuple[str, Mapping[str, set[str]]]]) -> list[str]:
    """A line per map name that stands for different maps among ``rows`` (each a row's label
    and its fingerprints by name, several where its evaluations differed), naming the rows."""
    by_name: dict[str, dict[str, list[str]]] = {}
    for row_label, prints in rows:
        for name, fingerprints in prints.items():
            for fingerprint in sorted(fingerprints):
                by_name.setdefault(name, {}).setdefault(fingerprint, []).append(row_label)
    lines = []
    for name, holders in sorted(by_name.items()):
        if len(holders) > 1:
            groups = "; ".join(
                f"map {fingerprint[:6]}: {', '.join(dict.fromkeys(labels))}"
                for fingerprint, labels in holders.items()
            )
            lines.append(
                f"**{name} names {len(holders)} different maps** ({groups}): its column"
                " compares rows on different maps, and a row's cell is its newest evaluation;"
                " evaluate again with map files (a map.yaml: folders) of distinct names"
            )
    return lines
