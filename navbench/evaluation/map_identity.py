"""Which map a map's name stood for in an evaluation, so that two files of one name are never
scored as one map.

A run holds each map it played as a tag (:data:`~navbench.envs.mapworld.names.MAP_TAG`, then
the name: the map's fingerprint and the file read), from its training and from every
evaluation. An evaluation of a run on another file of a name the run already knows (with
other cells) is refused before it plays; the same file edited since is played, with a
warning; and the report says where rows'
maps of one name differ (:func:`differing_maps`).
"""

from __future__ import annotations

import warnings
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from navbench.envs.mapworld.names import MAP_TAG, map_identity, tagged_maps
from navbench.evaluation.conditions import Condition, map_entry


def played_maps(
    env_params: dict[str, Any], conds: Iterable[Condition]
) -> dict[str, tuple[str, str]]:
    """The fingerprint and file (:func:`~navbench.envs.mapworld.names.map_identity`) of each
    map the conditions play, by name (``env_params``' ``map`` holds their entries); empty for
    a world without maps."""
    played: dict[str, tuple[str, str]] = {}
    for cond in conds:
        if cond.map and cond.map not in played:
            played[cond.map] = map_identity(map_entry(env_params.get("map"), cond.map))
    return played


def check_same_maps(
    tags: Mapping[str, str],
    trained: Any,
    env_params: dict[str, Any],
    played: dict[str, tuple[str, str]],
) -> None:
    """``ValueError`` naming ``--maps`` where a map about to be evaluated (``played``) is
    another file of the name of a map the run knows: tagged (``tags``) or, for a run tagged
    before fingerprints, ``trained`` (its world's ``map`` parameter, read now); a warning
    where it is the same file, edited since."""
    known_maps = tagged_maps(dict(tags))
    for label, (fingerprint, file) in played.items():
        known, known_file = known_maps.get(label, (None, ""))
        if not known_file:  # untagged (or a fingerprint alone): the training map, read now
            known, known_file = _trained_now(trained, label)
        if known is None or known == fingerprint:
            continue
        entry = map_entry(env_params.get("map"), label)
        if known_file == file:
            warnings.warn(
                f"{entry} changed since this run last played it (its cells, resolution or"
                f" origin): its results under {label} will be the edited map's",
                UserWarning,
                stacklevel=2,
            )
            continue
        raise ValueError(
            f"--maps: {entry} is named {label} in tables, as {known_file}, another map this"
            " run trained or was evaluated on; rename its file (a map.yaml: its folder) to"
            " keep their results apart"
        )


def _trained_now(trained: Any, label: str) -> tuple[str | None, str]:
    """The fingerprint and file of the training map named ``label`` as read now; ``(None,
    "")`` where there is none or it cannot be read."""
    from navbench.envs.mapworld.occupancy import MapError

    if not trained:
        return None, ""
    try:
        return map_identity(map_entry(trained, label))
    except (ValueError, MapError):
        return None, ""


def played_tags(played: dict[str, tuple[str, str]]) -> dict[str, str]:
    """The tags that record ``played`` (name -> fingerprint, file) on a run."""
    return {MAP_TAG + label: " ".join(identity) for label, identity in played.items()}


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
