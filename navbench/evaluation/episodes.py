"""Evaluation: a deterministic controller on explicitly seeded, held-out scenarios.

All episodes of a scenario family run as one batch of robots on the native vector env; robot
``i`` plays the episode whose scenario seed is ``seeds[i]`` (exactly one episode each), so two
controllers evaluated with the same seeds face the same scenarios (paired comparisons).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from navbench.evaluation.seeds import evaluation_seeds

__all__ = ["Controller", "EpisodeResult", "evaluation_seeds", "run_episodes", "success_rate"]

Controller = Callable[[NDArray[np.float32]], NDArray[np.floating]]


@dataclass(frozen=True)
class EpisodeResult:
    """One evaluation episode: its scenario seed, outcome, length (steps), duration (s),
    distance driven (m), straight-line start-goal distance (m) and smallest clearance (m)."""

    seed: int
    success: bool
    collision: bool
    timeout: bool
    steps: int
    time_s: float
    path_length_m: float
    start_goal_distance_m: float
    min_clearance_m: float
    episode_return: float
    shortest_path_m: float = float("nan")  # the oracle's plan (inf: unsolvable; nan: not planned)


def run_episodes(
    controller: Controller,
    seeds: Sequence[int],
    env_params: dict[str, Any] | None = None,
    env_name: str = "IndoorNav-v0",
) -> list[EpisodeResult]:
    """Play one episode per scenario seed with ``controller`` (observations ``(N, 16)`` ->
    actions ``(N, 2)``); returns the results in the order of ``seeds``."""
    from navbench.envs import make

    n = len(seeds)
    if n == 0:
        return []
    env = make(env_name, num_envs=n, autoreset_mode="Disabled", **(env_params or {}))
    obs, info = env.reset(seed=[int(s) for s in seeds])
    begin = getattr(controller, "begin", None)  # map-aware controllers (the oracle) plan here
    if begin is not None:
        begin(env.core)
    start = info["position"].copy()
    goal = env.core.goal.copy()
    position = start.copy()
    active = np.ones(n, dtype=bool)
    outcome = {k: np.zeros(n, dtype=bool) for k in ("success", "collision", "timeout")}
    steps = np.zeros(n, dtype=np.int64)
    path = np.zeros(n)
    clearance = info["clearance"].copy()
    returns = np.zeros(n)
    while active.any():
        obs, reward, terminated, truncated, info = env.step(controller(obs))
        moved = np.hypot(*(info["position"] - position).T)
        path += np.where(active, moved, 0.0)
        position = info["position"]
        returns += np.where(active, reward, 0.0)
        clearance = np.where(active, np.minimum(clearance, info["clearance"]), clearance)
        finished = terminated | truncated
        done = finished & active
        outcome["success"] |= done & info["is_success"]
        outcome["collision"] |= done & info["collision"]
        outcome["timeout"] |= done & truncated
        steps[done] = info["steps"][done]
        active &= ~done
        if active.any() and finished.any():
            # robots already counted start a throw-away episode so the batch can go on
            obs, _ = env.reset(options={"reset_mask": finished})
            position = np.where(finished[:, None], env.core.position, position)
    dt = env.config.dt
    straight = np.hypot(*(goal - start).T)
    return [
        EpisodeResult(
            seed=int(seeds[i]),
            success=bool(outcome["success"][i]),
            collision=bool(outcome["collision"][i]),
            timeout=bool(outcome["timeout"][i]),
            steps=int(steps[i]),
            time_s=float(steps[i] * dt),
            path_length_m=float(path[i]),
            start_goal_distance_m=float(straight[i]),
            min_clearance_m=float(clearance[i]),
            episode_return=float(returns[i]),
        )
        for i in range(n)
    ]


def success_rate(results: Sequence[EpisodeResult]) -> float:
    """Fraction of successful episodes (0 for no episodes)."""
    return float(np.mean([r.success for r in results])) if results else 0.0


def trace_episode(
    controller: Controller,
    seed: int,
    env_params: dict[str, Any] | None = None,
    env_name: str = "navbench/IndoorNav-v0",
) -> Any:
    """Play scenario ``seed`` once with ``controller`` on the single env of one of navbench's
    worlds and return its :class:`~navbench.envs.trace.EpisodeTrace` (outcome filled in)."""
    from dataclasses import replace

    import gymnasium as gym

    from navbench.envs import resolve

    env = gym.make(resolve(env_name), **(env_params or {})).unwrapped
    obs, info = env.reset(seed=seed)
    terminated = truncated = False
    while not (terminated or truncated):
        obs, _, terminated, truncated, info = env.step(controller(obs[None])[0])
    outcome = "success" if info["is_success"] else "collision" if info["collision"] else "timeout"
    return replace(env.trace(), outcome=outcome)
