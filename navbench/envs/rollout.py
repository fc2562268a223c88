"""Rollouts: a deterministic controller on explicitly seeded scenarios, one episode each, as
validation during training and evaluation play them.

All episodes of a scenario family run as one batch of robots on the native vector env; robot
``i`` plays the episode whose scenario seed is ``seeds[i]`` (exactly one episode each), so two
controllers evaluated with the same seeds face the same scenarios (paired comparisons).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np
from numpy.typing import NDArray

from navbench.envs.seeds import evaluation_seeds
from navbench.envs.trajectory import Trajectory, TrajectoryRecorder

__all__ = [
    "Controller",
    "EpisodeResult",
    "EpisodeValues",
    "evaluation_seeds",
    "run_episodes",
    "success_rate",
    "trace_episode",
]

Controller = Callable[[NDArray[np.float32]], NDArray[np.floating]]
#: What an episode's values are made of: its trajectory -> ``{name: value}`` (evaluation
#: passes every registered metric's, :func:`navbench.evaluation.metrics.episode_values`).
EpisodeValues = Callable[[Trajectory], dict[str, float]]


@dataclass(frozen=True)
class EpisodeResult:
    """One evaluation episode: its scenario seed, outcome, length (steps), duration (s),
    distance driven (m), straight-line start-goal distance (m), smallest clearance (m), return,
    the oracle's shortest path (m) and ``values``: per-episode values computed from its
    trajectory (in an evaluation, every registered metric's that declares one:
    :func:`navbench.evaluation.metrics.episode_values`)."""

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
    shortest_path_m: float = math.nan  # the oracle's plan (inf: unsolvable; nan: not planned)
    values: dict[str, float] = field(default_factory=dict, compare=False)

    def row(self) -> dict[str, Any]:
        """Its ``episodes.csv`` columns: the fixed ones, then the metrics' values."""
        fixed = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "values"}
        fixed["scenario_seed"] = fixed.pop("seed")
        fixed["return"] = fixed.pop("episode_return")
        order = [*_ROW_ORDER, *(k for k in fixed if k not in _ROW_ORDER)]
        return {**{k: fixed[k] for k in order}, **self.values}


#: The first columns of ``episodes.csv``, in navbench 0.2's order.
_ROW_ORDER = (
    "scenario_seed",
    "success",
    "collision",
    "timeout",
    "steps",
    "time_s",
    "path_length_m",
    "start_goal_distance_m",
    "min_clearance_m",
    "shortest_path_m",
    "return",
)


def run_episodes(
    controller: Controller,
    seeds: Sequence[int],
    env_params: dict[str, Any] | None = None,
    env_name: str = "IndoorNav-v0",
    shortest_paths: Sequence[float] | None = None,
    episode_values: EpisodeValues | None = None,
) -> list[EpisodeResult]:
    """Play one episode per scenario seed with ``controller`` (observations ``(N, 16)`` ->
    actions ``(N, 2)``); returns the results in the order of ``seeds``, each with the values
    ``episode_values`` makes of its trajectory (none without it); ``shortest_paths``, one per
    seed, are the oracle's plans that SPL-like values need."""
    from navbench.envs import make

    n = len(seeds)
    if n == 0:
        return []
    env = make(env_name, num_envs=n, autoreset_mode="Disabled", **(env_params or {}))
    obs, info = env.reset(seed=[int(s) for s in seeds])
    begin = getattr(controller, "begin", None)  # map-aware controllers (the oracle) plan here
    if begin is not None:
        begin(env.core)
    tape = _EpisodeTape(info, env.config, env.core.goal, episode_values)
    while tape.active.any():
        started = time.perf_counter()
        action = controller(obs)
        seconds = time.perf_counter() - started
        obs, reward, terminated, truncated, info = env.step(action)
        finished = tape.step(action, reward, terminated, truncated, info, seconds)
        if tape.active.any() and finished.any():
            # robots already counted start a throw-away episode so the batch can go on
            obs, _ = env.reset(options={"reset_mask": finished})
            tape.position = np.where(finished[:, None], env.core.position, tape.position)
    # math.nan itself where unplanned: results compare equal as they did (nan is nan)
    plans = [math.nan] * n if shortest_paths is None else [float(d) for d in shortest_paths]
    return [tape.result(i, int(seeds[i]), plans[i]) for i in range(n)]


class _EpisodeTape:
    """The running totals and the trajectories of a batch of robots, one episode each."""

    def __init__(
        self,
        info: dict[str, Any],
        config: Any,
        goal: NDArray[np.float64],
        values: EpisodeValues | None,
    ) -> None:
        n = len(info["position"])
        self.dt = config.dt
        self.start = info["position"].copy()
        self.position = self.start.copy()
        self.straight = np.hypot(*(goal - self.start).T)
        self.active = np.ones(n, dtype=bool)
        self.outcome = {k: np.zeros(n, dtype=bool) for k in ("success", "collision", "timeout")}
        self.steps = np.zeros(n, dtype=np.int64)
        self.path = np.zeros(n)
        self.clearance = info["clearance"].copy()
        self.returns = np.zeros(n)
        # the step-by-step record only where values are made of it (not for validation)
        self.values: EpisodeValues | None = values
        self.recorder = TrajectoryRecorder(info, config, goal) if values is not None else None

    def step(
        self, action: Any, reward: Any, terminated: Any, truncated: Any, info: Any, seconds: float
    ) -> NDArray[np.bool_]:
        """Count one step (``seconds``: the controller's call); returns which robots' episodes
        (counted or throw-away) ended."""
        active = self.active
        if self.recorder is not None:
            self.recorder.step(action, info, seconds)
        moved = np.hypot(*(info["position"] - self.position).T)
        self.path += np.where(active, moved, 0.0)
        self.position = info["position"]
        self.returns += np.where(active, reward, 0.0)
        self.clearance = np.where(
            active, np.minimum(self.clearance, info["clearance"]), self.clearance
        )
        finished = terminated | truncated
        done = finished & active
        self.outcome["success"] |= done & info["is_success"]
        self.outcome["collision"] |= done & info["collision"]
        self.outcome["timeout"] |= done & truncated
        self.steps[done] = info["steps"][done]
        self.active = active & ~done
        return finished

    def result(self, i: int, seed: int, shortest_path_m: float) -> EpisodeResult:
        """Robot ``i``'s episode, with the values of its trajectory."""
        steps, success = int(self.steps[i]), bool(self.outcome["success"][i])
        found = {}
        if self.values is not None and self.recorder is not None:
            found = self.values(self.recorder.trajectory(i, steps, success, shortest_path_m))
        return EpisodeResult(
            seed=seed,
            success=success,
            collision=bool(self.outcome["collision"][i]),
            timeout=bool(self.outcome["timeout"][i]),
            steps=steps,
            time_s=float(steps * self.dt),
            path_length_m=float(self.path[i]),
            start_goal_distance_m=float(self.straight[i]),
            min_clearance_m=float(self.clearance[i]),
            episode_return=float(self.returns[i]),
            shortest_path_m=shortest_path_m,
            values=found,
        )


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
