"""``reactive``: a sensor-only controller, the bar a learning agent must clear.

It sees exactly the agents' observation (12 range readings, goal distance and bearing, speed)
and no map. Each step it picks the ray direction that best trades openness against deviation
from the goal bearing, turns toward it (at most ``max_turn``), and sets the speed from the free
distance ahead. No learning, no memory, fully vectorised over robots.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from navbench.envs.config import IndoorNavConfig


@dataclass(frozen=True)
class ReactiveController:
    """Maps observations ``(N, n_rays + 4)`` to actions ``(N, 2)`` in [-1, 1].

    Attributes:
        lookahead: free distance (m) at which a direction counts as fully open.
        deviation_cost: score lost per radian between a direction and the goal bearing.
        slow_distance: free distance (m) ahead under which the robot slows to ``min_speed``.
    """

    config: IndoorNavConfig
    lookahead: float = 4.0
    deviation_cost: float = 0.6
    slow_distance: float = 3.0
    min_speed: float = 0.3

    def __call__(self, obs: NDArray[np.floating]) -> NDArray[np.float32]:
        cfg = self.config
        obs = np.asarray(obs, dtype=np.float64)
        r = cfg.n_rays
        angles = np.asarray(cfg.ray_angles)
        readings = obs[:, :r] * cfg.sensor_range
        # A direction is as open as its neighbours allow: the body is wider than a ray.
        padded = np.pad(readings, ((0, 0), (1, 1)), mode="edge")
        free = np.minimum(np.minimum(padded[:, :-2], padded[:, 1:-1]), padded[:, 2:])
        goal_distance = obs[:, r] * cfg.goal_scale
        bearing = np.arctan2(obs[:, r + 1], obs[:, r + 2])
        speed = obs[:, r + 3] * cfg.max_speed

        needed = np.minimum(goal_distance, self.lookahead)[:, None]
        openness = np.minimum(free / needed, 1.0)
        deviation = np.abs(angles[None, :] - bearing[:, None])
        score = openness - self.deviation_cost * deviation / np.pi
        score = np.where(free > cfg.robot_radius + 0.6, score, score - 10.0)
        best = np.argmax(score, axis=1)
        rows = np.arange(len(obs))
        target = angles[best]
        # Head straight for the goal when its own direction is open.
        nearest = np.argmin(np.abs(angles[None, :] - bearing[:, None]), axis=1)
        direct = (np.abs(bearing) <= np.pi / 2) & (free[rows, nearest] >= needed[:, 0])
        target = np.where(direct, bearing, target)
        # Goal behind and nothing open ahead: turn on the spot toward the goal.
        behind = np.abs(bearing) > np.pi / 2
        target = np.where(behind, np.sign(bearing) * np.pi, target)
        turn = np.clip(target / cfg.max_turn, -1.0, 1.0)

        ahead = free[rows, best]
        ahead = np.where(direct, free[rows, nearest], ahead)
        desired = cfg.max_speed * np.clip(
            (ahead - cfg.robot_radius - 0.5) / self.slow_distance, 0.0, 1.0
        )
        desired = np.maximum(desired, self.min_speed) * (1.0 - 0.6 * np.abs(turn))
        desired = np.where(behind, 0.0, desired)
        desired = np.minimum(desired, goal_distance + cfg.goal_tolerance)
        accel = np.clip((desired - speed) / (cfg.max_accel * cfg.dt), -1.0, 1.0)
        return np.stack([accel, turn], axis=1).astype(np.float32)
