"""Evaluation episodes: a deterministic controller on explicitly seeded, held-out scenarios,
with every registered metric's per-episode value (:mod:`navbench.evaluation.metrics`).

The rollout itself is :mod:`navbench.envs.rollout` (training's validation plays it too); this
module is where navbench 0.2 had it, and fills in the metrics.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from navbench.envs.rollout import (
    Controller,
    EpisodeResult,
    success_rate,
    trace_episode,
)
from navbench.envs.rollout import run_episodes as play_episodes
from navbench.envs.seeds import evaluation_seeds

__all__ = [
    "Controller",
    "EpisodeResult",
    "evaluation_seeds",
    "run_episodes",
    "success_rate",
    "trace_episode",
]


def run_episodes(
    controller: Controller,
    seeds: Sequence[int],
    env_params: dict[str, Any] | None = None,
    env_name: str = "IndoorNav-v0",
    shortest_paths: Sequence[float] | None = None,
) -> list[EpisodeResult]:
    """Play one episode per scenario seed with ``controller`` (observations ``(N, 16)`` ->
    actions ``(N, 2)``); returns the results in the order of ``seeds``, each with every
    registered metric's per-episode value (``shortest_paths``, one per seed: the oracle's
    plans, which SPL-like metrics need)."""
    from navbench.evaluation.metrics import episode_values

    return play_episodes(
        controller, seeds, env_params, env_name, shortest_paths, episode_values=episode_values
    )
