"""Which map a map's name stood for in an evaluation, so that two files of one name are never
scored as one map.

A run holds each map it played as a tag (:data:`~navbench.envs.mapworld.names.MAP_TAG`, then
the name: the map's fingerprint and entry), from its training and from every evaluation. An
evaluation of a run on another file of a name the run already knows is refused before it
plays; the same file edited since is played, with a warning; and the report says where rows'
maps of one name differ (:func:`differing_maps`).
"""

from __future__ import annotations

import warnings
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from navbench.envs.mapworld.names import MAP_TAG, tagged_maps
from navbench.evaluation.conditions import Condition, map_entry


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
    """``ValueError`` naming ``--maps`` where a map about to be evaluated is another file of
    the name of a map the run knows (its ``tags``; for a run tagged before fingerprints,
    ``trained``, its world's ``map`` parameter, read now); a warning where it is the same entry,
    edited since."""
    known_maps = tagged_maps(dict(tags))
    for label, fingerprint in prints.items():
        entry = map_entry(env_params.get("map"), label)
        known, known_entry = known_maps.get(label) or _trained_now(trained, label)
        if known is None or known == fingerprint:
            continue
        if known_entry == entry:
            warnings.warn(
                f"{entry} changed since this run last played it (its cells, resolution or"
                f" origin): its results under {label} will be the edited map's",
                UserWarning,
                stacklevel=2,
            )
            continue
        raise ValueError(
            f"--maps: {entry} is named {label} in tables, as {known_entry}, another map this"
            " run trained or was evaluated on; rename its file (a map.yaml: its folder) to"
            " keep their results apart"
        )


def _trained_now(trained: Any, label: str) -> tuple[str | None, str | None]:
    """The fingerprint (read now) and entry of the training map named ``label``; ``(None,
    None)`` where there is none or it cannot be read."""
    from navbench.envs.mapworld.config import occupancy_of
    from navbench.envs.mapworld.occupancy import MapError

    if not trained:
        return None, None
    try:
        entry = map_entry(trained, label)
        return occupancy_of(entry).fingerprint(), entry
    except (ValueError, MapError):
        return None, None


def played_tags(env_params: dict[str, Any], prints: dict[str, str]) -> dict[str, str]:
    """The tags that record the maps of ``prints`` (name -> fingerprint) on a run."""
    return {
        MAP_TAG + label: f"{fingerprint} {map_entry(env_params.get('map'), label)}"
        for label, fingerprint in prints.items()
    }


def tagged_fingerprints(tags: Mapping[str, str]) -> dict[str, str]:
    """A run's map fingerprints by name, from its tags."""
    return {name: print_ for name, (print_, _) in tagged_maps(dict(tags)).items()}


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
