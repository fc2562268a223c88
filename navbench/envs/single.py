"""A single-robot gymnasium ``Env`` made from any navbench vector env, so that ``gym.make``
works for a world registered through the ``navbench.envs`` entry points with a vector-env
factory only (and that declares no single env of its own, see
:class:`~navbench.envs.features.WorldFeatures`)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np


class VectorAsSingleEnv(gym.Env):  # type: ignore[type-arg]
    """One robot of ``factory(num_envs=1, autoreset_mode="Disabled", **params)``: ``reset``
    and ``step`` return that robot's row of the vector env's outputs (info arrays indexed at
    robot 0). ``reset(seed=s)`` plays the scenario robot 0 of a vector env seeded ``s`` plays."""

    metadata: dict[str, Any] = {"render_modes": []}  # noqa: RUF012 (gymnasium's convention)

    def __init__(self, factory: Callable[..., Any], **params: Any) -> None:
        self.vector = factory(num_envs=1, autoreset_mode="Disabled", **params)
        self.observation_space = self.vector.single_observation_space
        self.action_space = self.vector.single_action_space

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        super().reset(seed=seed)
        obs, info = self.vector.reset(seed=None if seed is None else [seed], options=options)
        return obs[0], _first(info)

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.vector.step(np.asarray(action)[None])
        return obs[0], float(reward[0]), bool(terminated[0]), bool(truncated[0]), _first(info)

    def close(self) -> None:
        self.vector.close()


def _first(info: dict[str, Any]) -> dict[str, Any]:
    """Robot 0's part of a vector env's info (arrays indexed, dicts recursed)."""
    out: dict[str, Any] = {}
    for key, value in info.items():
        if isinstance(value, dict):
            out[key] = _first(value)
        elif isinstance(value, np.ndarray) and value.ndim > 0:
            out[key] = value[0]
        else:
            out[key] = value
    return out
