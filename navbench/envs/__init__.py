"""navbench's worlds and the environment registry (gymnasium's).

``navbench.envs.make(name, num_envs=N, **params)`` builds a registered environment as a native
vector env; :data:`ENVS` lists what navbench can train on (see :mod:`.registration`).
:mod:`.contract` says what navbench needs from an environment and checks it. Importing
``navbench`` registers ``navbench/IndoorNav-v0`` and ``navbench/IndoorNavDynamic-v0`` with
gymnasium; the simulator modules are imported on first use of their names.
:func:`load_map` reads a ROS / Nav2 occupancy-grid map (:mod:`.occupancy`).
"""

from __future__ import annotations

import importlib
from typing import Any

from navbench.envs.registration import ENVS, STATIC_WORLD, make, register, resolve

ENV_ID = STATIC_WORLD
DYNAMIC_ENV_ID = "navbench/IndoorNavDynamic-v0"

_LAZY = {
    "IndoorNavConfig": "navbench.envs.config",
    "RewardConfig": "navbench.envs.config",
    "IndoorNavEnv": "navbench.envs.gym_env",
    "IndoorNavVectorEnv": "navbench.envs.gym_env",
    "IndoorNavCore": "navbench.envs.indoor",
    "Scenario": "navbench.envs.scenario",
    "lattice_sites": "navbench.envs.scenario",
    "DynamicNavConfig": "navbench.envs.dynamic",
    "DynamicNavEnv": "navbench.envs.dynamic_env",
    "DynamicNavVectorEnv": "navbench.envs.dynamic_env",
    "MapError": "navbench.envs.mapworld.occupancy",
    "OccupancyMap": "navbench.envs.mapworld.occupancy",
    "load_map": "navbench.envs.mapworld.occupancy",
}

__all__ = [
    "DYNAMIC_ENV_ID",
    "ENVS",
    "ENV_ID",
    "STATIC_WORLD",
    "DynamicNavConfig",
    "DynamicNavEnv",
    "DynamicNavVectorEnv",
    "IndoorNavConfig",
    "IndoorNavCore",
    "IndoorNavEnv",
    "IndoorNavVectorEnv",
    "MapError",
    "OccupancyMap",
    "RewardConfig",
    "Scenario",
    "lattice_sites",
    "load_map",
    "make",
    "register",
    "resolve",
]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'navbench.envs' has no attribute {name!r}")
