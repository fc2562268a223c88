"""gymnasium faces of IndoorNavDynamic-v0 (IndoorNav with pedestrians): the single ``Env`` and
the native ``VectorEnv`` of IndoorNav, on :class:`~navbench.envs.dynamic.DynamicNavCore`."""

from __future__ import annotations

from typing import Any, ClassVar

from navbench.envs.dynamic import DynamicNavConfig, DynamicNavCore
from navbench.envs.features import CONDITION_KEYWORDS, WorldFeatures
from navbench.envs.gym_env import IndoorNavEnv, IndoorNavVectorEnv

DYNAMIC_ENV_ID = "navbench/IndoorNavDynamic-v0"


class DynamicNavEnv(IndoorNavEnv):
    """One robot crossing a cylinder-cluttered room among walking pedestrians
    (``navbench/IndoorNavDynamic-v0``); parameters: :class:`DynamicNavConfig`."""

    config_class: ClassVar[type[Any]] = DynamicNavConfig
    core_class: ClassVar[type[Any]] = DynamicNavCore


class DynamicNavVectorEnv(IndoorNavVectorEnv):
    """IndoorNav's room with pedestrians (discs walking at 0.5-1.5 m/s), N robots as arrays."""

    config_class: ClassVar[type[Any]] = DynamicNavConfig
    core_class: ClassVar[type[Any]] = DynamicNavCore
    #: Moving obstacles: no static-map plan (no SPL, no oracle); drawn; every condition.
    features: ClassVar[WorldFeatures] = WorldFeatures(
        scene=True,
        single_env="navbench.envs.dynamic_env:DynamicNavEnv",
        conditions=CONDITION_KEYWORDS,
    )
