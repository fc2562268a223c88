"""What a navbench policy reads and what its actions do, in physical units: the observation
layout and action limits of the world it was trained in, for a robot that runs it outside
navbench (the export's metadata, the scan adapter).

Observation (float32, ``n_rays + 4`` values): ``n_rays`` range readings divided by
``sensor_range`` (rays at ``ray_angles`` relative to the heading, each the distance to the
first obstacle surface, capped at ``sensor_range``), the goal distance divided by
``goal_scale`` and capped at 1, ``sin`` and ``cos`` of the goal's bearing relative to the
heading, and the speed divided by ``max_speed``. Action (two values in [-1, 1]): a speed
change of ``a[0] * max_accel * dt`` (m/s, the speed then clipped to [0, max_speed]) and a
heading change of ``a[1] * max_turn`` (rad), over one step of ``dt`` seconds.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields
from typing import Any


@dataclass(frozen=True)
class ObservationLayout:
    """A world's observation and action in physical units (see the module docstring)."""

    env: str
    ray_angles_rad: tuple[float, ...]  # relative to the heading, counter-clockwise positive
    sensor_range_m: float
    goal_scale_m: float
    max_speed_mps: float
    max_accel_mps2: float
    max_turn_rad: float  # per step
    dt_s: float

    @classmethod
    def from_metadata(cls, layout: Mapping[str, Any] | str | bytes) -> ObservationLayout:
        """The layout an export carries (its ``navbench.layout`` metadata: the mapping
        :meth:`describe` made, or its JSON text, as a string or as the bytes TorchScript's
        ``_extra_files`` give), so a robot needs the file alone; a field missing is a
        ``ValueError`` naming it."""
        if isinstance(layout, bytes | bytearray):
            layout = layout.decode("utf-8")
        data = json.loads(layout) if isinstance(layout, str) else dict(layout)
        names = [f.name for f in fields(cls)]
        missing = [name for name in names if name not in data]
        if missing:
            raise ValueError(f"layout: no {missing[0]} (give an export's navbench.layout)")
        values = {name: data[name] for name in names}
        values["ray_angles_rad"] = tuple(float(a) for a in values["ray_angles_rad"])
        return cls(**values)

    @property
    def n_rays(self) -> int:
        """How many range readings the observation starts with."""
        return len(self.ray_angles_rad)

    @property
    def obs_dim(self) -> int:
        """The observation's length: the readings, goal range, bearing (sin, cos), speed."""
        return self.n_rays + 4

    def describe(self) -> dict[str, Any]:
        """The layout as JSON-able data: the parameters, then what each observation index and
        each action component means (the export's metadata)."""
        rays = f"0..{self.n_rays - 1}"
        return {
            **asdict(self),
            "observation": [
                f"{rays}: range along ray_angles_rad[i] / sensor_range_m, in [0, 1]",
                f"{self.n_rays}: min(goal distance / goal_scale_m, 1)",
                f"{self.n_rays + 1}, {self.n_rays + 2}: sin, cos of the goal bearing from the "
                "heading (rad, counter-clockwise positive)",
                f"{self.n_rays + 3}: speed / max_speed_mps, in [0, 1]",
            ],
            "action": [
                "0: speed change a0 * max_accel_mps2 * dt_s (m/s), speed clipped to "
                "[0, max_speed_mps]",
                "1: heading change a1 * max_turn_rad (rad), applied before driving dt_s",
            ],
        }


def observation_layout(env: str, env_params: dict[str, Any] | None = None) -> ObservationLayout:
    """The layout of navbench world ``env`` with ``env_params`` (its defaults for the rest);
    ``ValueError`` naming ``env`` for a world that is not navbench's (its observation is its
    own)."""
    from navbench.envs.registration import resolve, world_config

    config_class = world_config(env)
    if config_class is None:
        raise ValueError(
            f"env: {env} is not one of navbench's worlds (navbench list envs); its observation "
            "layout is its own"
        )
    config = config_class(**(env_params or {}))
    return ObservationLayout(
        env=resolve(env),
        ray_angles_rad=tuple(float(a) for a in config.ray_angles),
        sensor_range_m=float(config.sensor_range),
        goal_scale_m=float(config.goal_scale),
        max_speed_mps=float(config.max_speed),
        max_accel_mps2=float(config.max_accel),
        max_turn_rad=float(config.max_turn),
        dt_s=float(config.dt),
    )
