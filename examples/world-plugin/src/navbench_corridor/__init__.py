"""A corridor world for navbench: IndoorNav's physics in a 40 m x 9 m hall with 12 cylinders
and a goal at least 25 m away. One module, one entry point (pyproject.toml)."""

from __future__ import annotations

from typing import Any

from navbench.envs import IndoorNavVectorEnv

CORRIDOR = {
    "arena_size": (40.0, 9.0),
    "n_obstacles": 12,
    "min_start_goal_distance": 25.0,
    "max_steps": 80,
}


class CorridorVectorEnv(IndoorNavVectorEnv):
    """A 40 m x 9 m corridor with 12 cylinders; the goal 25+ m down the hall."""

    def __init__(self, num_envs: int = 1, **params: Any) -> None:
        super().__init__(num_envs=num_envs, **{**CORRIDOR, **params})
