"""The name of the world an evaluation ran in, as its runs are tagged: the env id and every
parameter that differs from the world's defaults (the report groups rows by it).
"""

from __future__ import annotations

import re
from typing import Any

#: The world an evaluation ran in (see :func:`world_label`), on every run it logged to.
EVAL_ENV_TAG = "navbench.eval_env"

#: Parameters that are an evaluation's conditions, not its world.
_CONDITION_PARAMS = (
    "n_obstacles",
    "action_fault",
    "action_fault_prob",
    "sensor_noise_std",
    "map",  # a map world's maps are its conditions' places
)


def world_label(env_name: str, env_params: dict[str, Any]) -> str:
    """A short name of an evaluation's world: the env id and every parameter that differs from
    the world's defaults (the obstacle count, faults and noise are conditions, not the world),
    e.g. ``navbench/IndoorNav-v0 arena_size=24x24 max_steps=60``."""
    from navbench.envs.registration import resolve, world_config

    defaults = world_config(env_name)
    base = defaults() if defaults is not None else None
    parts = [resolve(env_name)]
    for key, value in sorted(env_params.items()):
        if value is None or key in _CONDITION_PARAMS:
            continue  # None: the world's own choice (a map world's arena size, its map's)
        if base is not None and _same(getattr(base, key, None), value):
            continue
        if isinstance(value, (list, tuple)):
            value = "x".join(f"{v:g}" if isinstance(v, float) else str(v) for v in value)
        elif isinstance(value, dict):
            value = ",".join(f"{k}={v}" for k, v in sorted(value.items()))
        parts.append(f"{key}={value:g}" if isinstance(value, float) else f"{key}={value}")
    return " ".join(parts)


#: A parameter left to the world, as labels up to navbench 0.3.0 wrote it.
_LEFT_TO_THE_WORLD = re.compile(r"[A-Za-z_]\w*=None")


def _same(default: Any, value: Any) -> bool:
    """Whether a parameter ``value`` (as a spec or a file holds it) is the world's default."""
    from dataclasses import asdict, is_dataclass

    if is_dataclass(default) and isinstance(value, dict):
        return asdict(default) == value  # type: ignore[arg-type]
    return bool(default == (tuple(value) if isinstance(value, list) else value))


def read_world_label(tag: str) -> str:
    """A world label as tagged (:data:`EVAL_ENV_TAG`) in today's form: labels written up to
    navbench 0.3.0 named the parameters left to the world as ``key=None`` (every map-world
    run's ``arena_size=None``), which :func:`world_label` leaves out since."""
    return " ".join(part for part in tag.split(" ") if not _LEFT_TO_THE_WORLD.fullmatch(part))
