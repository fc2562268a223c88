"""gymnasium faces of IndoorNavMap-v0: the single ``Env`` and the native ``VectorEnv`` of
IndoorNav, on :class:`~navbench.envs.mapworld.core.MapNavCore` with a
:class:`~navbench.envs.mapworld.config.MapNavConfig`."""

from __future__ import annotations

from typing import Any, ClassVar

from navbench.envs.features import WorldFeatures
from navbench.envs.gym_env import IndoorNavEnv, IndoorNavVectorEnv
from navbench.envs.mapworld.config import MapNavConfig
from navbench.envs.mapworld.core import MapNavCore

MAP_ENV_ID = "navbench/IndoorNavMap-v0"
#: The conditions a map world takes: faults and sensor noise (its obstacles are its map's).
MAP_CONDITIONS = ("action_fault", "action_fault_prob", "sensor_noise_std")


class MapNavEnv(IndoorNavEnv):
    """One delivery robot on a floor plan (a ROS occupancy-grid map), ``navbench/
    IndoorNavMap-v0``; parameters: :class:`MapNavConfig` (``map=`` a YAML path or a list)."""

    config_class: ClassVar[type[Any]] = MapNavConfig
    core_class: ClassVar[type[Any]] = MapNavCore

    @property
    def map_index(self) -> int:
        """The episode's map: its index in ``config.maps``."""
        return int(self._core.map_index[0])


class MapNavVectorEnv(IndoorNavVectorEnv):
    """Floor plans from ROS occupancy-grid maps (a depot, an office), N robots as arrays."""

    config_class: ClassVar[type[Any]] = MapNavConfig
    core_class: ClassVar[type[Any]] = MapNavCore
    #: A static map (the oracle plans on its cells; pedestrians, if any, are not planned
    #: around); drawn; faults and sensor noise, no cylinder counts.
    features: ClassVar[WorldFeatures] = WorldFeatures(
        static_map=True,
        scene=True,
        single_env="navbench.envs.mapworld.env:MapNavEnv",
        conditions=MAP_CONDITIONS,
    )
