"""A condition played on several maps, pooled over them (the report's "all maps" column): each
seed run's episodes on every map together, where it played every map with one episode count.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import numpy as np

from navbench.evaluation.conditions import POOLED
from navbench.reporting.replaced import OWN, seed_order

if TYPE_CHECKING:
    from navbench.evaluation.conditions import Condition
    from navbench.reporting.rows import SeedResult


#: The statistics pooled over maps, weighted by episodes (per-episode rates and means);
#: ``spl`` (a mean over the solvable episodes) is weighted by solvable episodes and
#: ``mean_time_s`` by successes. Others (intervals, medians) are not pooled.
POOLED_BY_EPISODE = ("success_rate", "collision_rate", "timeout_rate", "spl")


def pooled_conditions(
    conds: dict[Condition, list[SeedResult]], by: str = "run_id"
) -> dict[Condition, list[SeedResult]]:
    """Each condition played on two or more maps, pooled over them (its map :data:`POOLED`):
    per seed run that played it on every one of those maps with one episode count, the
    episodes together (rates weighted by episodes, SPL by solvable episodes, the completion
    time by successes). A seed run whose maps had different episode counts is left out (its
    pool would weigh the maps otherwise than other rows'; :func:`uneven_pools` says which).
    ``by``: the :class:`SeedResult` field that tells a row's results apart (``run_id``: a
    training row's seed runs; ``seed``: a baseline's one result, from whichever run)."""
    out = {}
    for cond, per_run in _per_result_on_every_map(conds, by).items():
        pooled = [_pooled(list(on.values())) for on in per_run.values() if not _uneven(on)]
        if pooled:
            out[cond] = sorted(pooled, key=lambda r: r.seed)
    return out


def uneven_pools(conds: dict[Condition, list[SeedResult]], by: str = "run_id") -> list[str]:
    """A line per pooled condition some of whose seed runs played its maps with different
    episode counts (left out of :func:`pooled_conditions`), naming each such seed's counts."""
    lines = []
    for cond, per_run in sorted(_per_result_on_every_map(conds, by).items()):
        uneven = {next(iter(on.values())).seed: on for on in per_run.values() if _uneven(on)}
        if not uneven:
            continue
        counts = [
            (f"seed {seed}: " if seed != OWN else "")
            + ", ".join(f"{m} {int(r.stats.get('episodes', 0))}" for m, r in uneven[seed].items())
            for seed in seed_order(list(uneven))
        ]
        lines.append(
            f"{cond.label}: not pooled where the maps were played with different episode"
            f" counts a seed ({'; '.join(counts)}: a later, smaller evaluation of one map?), as"
            " such a pool weighs the maps otherwise than other rows'; evaluate every map with"
            " one --episodes"
        )
    return lines


def _per_result_on_every_map(
    conds: dict[Condition, list[SeedResult]], by: str
) -> dict[Condition, dict[str, dict[str, SeedResult]]]:
    """Per condition played on two or more maps (as its :data:`POOLED` one): per result
    (told apart by its field ``by``) present on every one of them, its result on each map
    (by map name)."""
    groups: dict[Condition, dict[str, list[SeedResult]]] = {}
    for cond, results in conds.items():
        if cond.map and cond.map != POOLED:
            groups.setdefault(cond._replace(map=POOLED), {})[cond.map] = results
    out: dict[Condition, dict[str, dict[str, SeedResult]]] = {}
    for cond, per_map in groups.items():
        if len(per_map) < 2:
            continue
        by_run = {m: {getattr(r, by): r for r in results} for m, results in per_map.items()}
        shared = set.intersection(*(set(runs) for runs in by_run.values()))
        out[cond] = {run: {m: runs[run] for m, runs in by_run.items()} for run in sorted(shared)}
    return out


def _uneven(on_maps: dict[str, SeedResult]) -> bool:
    """Whether one seed run played a condition's maps with different episode counts."""
    return len({r.stats.get("episodes") for r in on_maps.values()}) > 1


def _pooling_weights(key: str, results: list[SeedResult], episodes: np.ndarray) -> np.ndarray:
    """Each map's weight in the pooled ``key``: its episodes, or for SPL (a mean over the
    solvable episodes) its solvable episodes where every map logged its solvable rate."""
    if key == "spl" and all("solvable_rate" in r.stats for r in results):
        return episodes * np.array([r.stats["solvable_rate"] for r in results])
    return episodes


def _pooled(results: list[SeedResult]) -> SeedResult:
    """One seed run's results on several maps as one (see :func:`pooled_conditions`)."""
    episodes = np.array([r.stats.get("episodes", 0.0) for r in results], dtype=float)
    stats: dict[str, float] = {"episodes": float(episodes.sum())}
    for key in POOLED_BY_EPISODE:
        if all(key in r.stats for r in results):
            values = np.array([r.stats[key] for r in results])
            weights = _pooling_weights(key, results, episodes)
            if weights.sum() > 0:
                stats[key] = float((values * weights).sum() / weights.sum())
    wins = episodes * np.array([r.stats.get("success_rate", 0.0) for r in results])
    pairs = zip(wins, results, strict=True)
    timed = [(w, r.stats["mean_time_s"]) for w, r in pairs if "mean_time_s" in r.stats]
    if timed and sum(w for w, _ in timed) > 0:
        stats["mean_time_s"] = sum(w * t for w, t in timed) / sum(w for w, _ in timed)
        stats["time_low_s"] = stats["time_high_s"] = float("nan")  # no one seed's own interval
    return dataclasses.replace(results[0], stats=stats)
