"""A corridor world for navbench: IndoorNav's physics in a 40 m x 9 m hall with 12 cylinders
and a goal at least 25 m away. One module, one entry point (pyproject.toml), and one
declaration of what it offers (``features``): a static map, so navbench plans on it (SPL, the
oracle baseline), a scene it can draw, its single env for ``gym.make``, every condition."""

from __future__ import annotations

from typing import Any, ClassVar

from navbench.envs import IndoorNavEnv, IndoorNavVectorEnv
from navbench.envs.features import CONDITION_KEYWORDS, WorldFeatures

CORRIDOR = {
    "arena_size": (40.0, 9.0),
    "n_obstacles": 12,
    "min_start_goal_distance": 25.0,
    "max_steps": 80,
}


class CorridorEnv(IndoorNavEnv):
    """One robot in the corridor (what ``gym.make("corridor/Corridor-v0")`` builds)."""

    def __init__(self, render_mode: str | None = None, **params: Any) -> None:
        super().__init__(render_mode=render_mode, **{**CORRIDOR, **params})


class CorridorVectorEnv(IndoorNavVectorEnv):
    """A 40 m x 9 m corridor with 12 cylinders; the goal 25+ m down the hall."""

    features: ClassVar[WorldFeatures] = WorldFeatures(
        static_map=True,
        scene=True,
        single_env="navbench_corridor:CorridorEnv",
        conditions=CONDITION_KEYWORDS,
    )

    def __init__(self, num_envs: int = 1, **params: Any) -> None:
        super().__init__(num_envs=num_envs, **{**CORRIDOR, **params})
