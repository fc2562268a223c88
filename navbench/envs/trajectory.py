"""What an episode did, step by step: the :class:`Trajectory` a per-episode metric is computed
from (:mod:`navbench.evaluation.metrics`), and the :class:`TrajectoryRecorder` that keeps one
for every robot of a batch while :func:`~navbench.envs.rollout.run_episodes` plays it.

Units: positions and distances in m, headings in rad, speeds in m/s, times in s; commands are
the controller's actions clipped to [-1, 1] (``a[0]`` changes the speed, ``a[1]`` turns).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Trajectory:
    """One robot's episode of ``steps`` steps. State arrays hold ``steps + 1`` samples (the
    start, then the state after each step); per-step arrays hold ``steps``.

    Attributes:
        position: (steps + 1, 2) robot positions (m).
        heading: (steps + 1,) headings (rad, wrapped to [-pi, pi)).
        speed: (steps + 1,) speeds (m/s).
        clearance: (steps + 1,) distances to the nearest surface (m, capped far from any).
        pedestrian_gap: (steps + 1,) distance between the robot's and the nearest pedestrian's
            surfaces (m), or None in a world without pedestrians.
        command: (steps, 2) the controller's actions, clipped to [-1, 1].
        decision_s: (steps,) the controller's compute time per decision (s): the wall time of
            its call, shared equally among the robots it acted for.
        success: whether the goal was reached (else a collision or a time-out).
        goal: (2,) the goal (m).
        shortest_path_m: the oracle's shortest path from start to goal (m; inf: unsolvable;
            nan: not planned, as in worlds with moving obstacles).
        dt: the step length (s).
        max_speed: the world's speed limit (m/s; NaN for a world whose config has none).
    """

    position: FloatArray
    heading: FloatArray
    speed: FloatArray
    clearance: FloatArray
    pedestrian_gap: FloatArray | None
    command: FloatArray
    decision_s: FloatArray
    success: bool
    goal: FloatArray
    shortest_path_m: float = math.nan
    dt: float = 1.0
    max_speed: float = 2.0

    @property
    def steps(self) -> int:
        """Steps taken."""
        return len(self.command)

    @property
    def path_length_m(self) -> float:
        """Distance driven (m)."""
        return float(np.hypot(*np.diff(self.position, axis=0).T).sum())

    @property
    def time_s(self) -> float:
        """Duration (s)."""
        return self.steps * self.dt


class TrajectoryRecorder:
    """Keeps every robot's states, commands and decision times while a batch of ``n`` robots
    plays one episode each (robot ``i``'s episode is the first ``steps[i]`` steps)."""

    def __init__(self, info: Mapping[str, Any], config: Any, goal: FloatArray) -> None:
        self.config = config
        self.goal = goal.copy()
        self.states: list[dict[str, FloatArray]] = [self._state(info)]
        self.commands: list[FloatArray] = []
        self.decisions: list[float] = []  # seconds per robot, one value per step
        self._stacked: dict[str, FloatArray] | None = None

    def _state(self, info: Mapping[str, Any]) -> dict[str, FloatArray]:
        state = {k: np.asarray(info[k], dtype=np.float64).copy() for k in ("position", "clearance")}
        n = len(state["position"])
        for key in ("heading", "speed"):  # worlds that do not report them record NaN
            state[key] = np.asarray(info.get(key, np.full(n, np.nan)), dtype=np.float64).copy()
        if "pedestrians" in info:
            gap = np.linalg.norm(info["pedestrians"] - state["position"][:, None, :], axis=-1)
            radii = getattr(self.config, "robot_radius", 0.0)
            radii += getattr(self.config, "pedestrian_radius", 0.0)
            state["pedestrian_gap"] = gap.min(axis=1, initial=np.inf) - radii
        return state

    def step(self, action: NDArray[Any], info: Mapping[str, Any], seconds: float) -> None:
        """Record one step: the actions sent, the info that came back and the seconds the
        controller's call took."""
        command = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        self.commands.append(command)
        self.decisions.append(seconds / max(len(command), 1))
        self.states.append(self._state(info))

    def trajectory(
        self, robot: int, steps: int, success: bool, shortest_path_m: float = math.nan
    ) -> Trajectory:
        """Robot ``robot``'s episode of ``steps`` steps (call once the batch is done)."""
        if self._stacked is None:
            keys = self.states[0].keys()
            self._stacked = {k: np.stack([s[k] for s in self.states]) for k in keys}
            self._stacked["command"] = np.stack(self.commands) if self.commands else np.zeros(0)
        arrays = self._stacked
        return Trajectory(
            position=arrays["position"][: steps + 1, robot],
            heading=arrays["heading"][: steps + 1, robot],
            speed=arrays["speed"][: steps + 1, robot],
            clearance=arrays["clearance"][: steps + 1, robot],
            pedestrian_gap=(
                arrays["pedestrian_gap"][: steps + 1, robot] if "pedestrian_gap" in arrays else None
            ),
            command=arrays["command"][:steps, robot] if steps else np.zeros((0, 2)),
            decision_s=np.array(self.decisions[:steps]),
            success=success,
            goal=self.goal[robot],
            shortest_path_m=shortest_path_m,
            dt=float(self.config.dt),
            max_speed=float(getattr(self.config, "max_speed", math.nan)),  # not in the contract
        )
