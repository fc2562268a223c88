"""IndoorNav environments and the environment registry.

``navbench.envs.make(name, num_envs=N, **params)`` builds a registered environment as a native
vector env; ``register(name, factory, description)`` adds one (a factory is called as
``factory(num_envs=N, **params)`` and returns a ``gymnasium.vector.VectorEnv``). Other packages
add environments through the ``navbench.envs`` entry-point group. Importing this package also
registers ``navbench/IndoorNav-v0`` with gymnasium.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from navbench.envs.config import IndoorNavConfig, RewardConfig
from navbench.envs.gym_env import ENV_ID, IndoorNavEnv, IndoorNavVectorEnv
from navbench.envs.indoor import IndoorNavCore
from navbench.envs.scenario import Scenario, lattice_sites
from navbench.registry import Registry

__all__ = [
    "ENVS",
    "ENV_ID",
    "IndoorNavConfig",
    "IndoorNavCore",
    "IndoorNavEnv",
    "IndoorNavVectorEnv",
    "RewardConfig",
    "Scenario",
    "lattice_sites",
    "make",
    "register",
]

#: The environment registry: name -> vector-env factory.
ENVS: Registry[Any] = Registry("env", "navbench.envs")


def register(name: str, factory: Any, description: str = "") -> None:
    """Register a vector-env ``factory`` (called as ``factory(num_envs=N, **params)``)."""
    ENVS.register(name, factory, description)


def make(name: str, num_envs: int = 1, **params: Any) -> gym.vector.VectorEnv:
    """A registered environment as a native vector env of ``num_envs`` robots."""
    return ENVS.get(name)(num_envs=num_envs, **params)


def register_gymnasium_envs() -> None:
    """Register ``navbench/IndoorNav-v0`` (single env + vector entry point) with gymnasium."""
    if ENV_ID not in gym.registry:
        gym.register(
            id=ENV_ID,
            entry_point="navbench.envs.gym_env:IndoorNavEnv",
            vector_entry_point="navbench.envs.gym_env:IndoorNavVectorEnv",
        )


register(
    "IndoorNav-v0",
    IndoorNavVectorEnv,
    "the paper's room: lattice cylinders, 12 range rays, 2-D unicycle robot",
)
register_gymnasium_envs()
