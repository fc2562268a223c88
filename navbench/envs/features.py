"""What a world offers beyond the environment contract, declared by the world itself.

A world's vector env class (or factory) says what it offers in a ``features`` attribute, a
:class:`WorldFeatures`; evaluation and reporting ask :func:`world_features`, never the world's
id. A world that declares nothing offers the contract alone (:mod:`navbench.envs.contract`):
it trains and evaluates, without SPL, the oracle or the episode pictures.

Declaring a static map (``static_map=True``) is what gives a world SPL, the field's
path-efficiency metrics and the oracle baseline: the oracle plans on the env's
``core.obstacles`` (cylinders, ``(N, K, 2)`` centres in m, radius ``config.obstacle_radius``)
with its ``config``, as in IndoorNav-v0.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

#: The keywords that navbench's evaluation conditions set (obstacle count, action faults,
#: sensor noise), which a world takes if its features say so.
CONDITION_KEYWORDS = ("n_obstacles", "action_fault", "action_fault_prob", "sensor_noise_std")


@dataclass(frozen=True)
class WorldFeatures:
    """What a world offers (all off unless declared).

    Attributes:
        static_map: its obstacles never move and ``core.obstacles`` holds them, so the oracle
            plans on it (SPL, path efficiency, SoftSPL, BARN's score, the ``oracle``
            baseline).
        scene: its episodes can be drawn by navbench (``navbench demo``, the report's
            trajectory figures): a navbench-style ``config`` (arena, cylinders) and trace.
        single_env: the gymnasium entry point of its single-robot env (``"module:Class"``),
            so ``gym.make`` works; None: navbench's adapter of the vector env is used.
        conditions: the condition keywords it takes (of :data:`CONDITION_KEYWORDS`);
            evaluation refuses a condition that sets another, in one line. None (a world
            that declares nothing): they are passed on as given, as navbench 0.2 did.
    """

    static_map: bool = False
    scene: bool = False
    single_env: str | None = None
    conditions: tuple[str, ...] | None = None


#: What a world that declares nothing offers.
CONTRACT_ONLY = WorldFeatures()


def declared_features(factory: Any) -> WorldFeatures:
    """What a vector-env class or factory declares in its own ``features`` attribute. A class
    does not inherit its base's declaration: a subclass (the corridor example of IndoorNav) is
    another world, with its own single env and its own map, and says what it offers."""
    own = vars(factory).get("features") if isinstance(factory, type) else None
    declared = own if isinstance(factory, type) else getattr(factory, "features", None)
    return declared if isinstance(declared, WorldFeatures) else CONTRACT_ONLY


def world_features(name: str) -> WorldFeatures:
    """The features the world registered as ``name`` declares (:data:`CONTRACT_ONLY` if it
    declares none); ``KeyError`` for an unknown world."""
    from navbench.envs.registration import ENVS

    return declared_features(ENVS.get(name))


def world_env_config(name: str, params: dict[str, Any]) -> Any:
    """The ``config`` of the world ``name`` built with ``params`` (one robot): the parameters
    a controller or a drawing of that world needs, the world's own defaults included."""
    from navbench.envs.registration import make

    env = make(name, num_envs=1, **params)
    try:
        return env.config
    finally:
        env.close()


#: The value of each condition keyword that asks for nothing (no obstacles, fault or noise).
NEUTRAL: dict[str, Any] = {
    "n_obstacles": 0,
    "action_fault": "none",
    "action_fault_prob": 0.0,
    "sensor_noise_std": 0.0,
}


def refused_condition_keywords(name: str, params: dict[str, Any]) -> list[str]:
    """The condition keywords in ``params`` that the world ``name`` does not take and that ask
    for something (a keyword at its :data:`NEUTRAL` value is never refused: it is left out,
    see :func:`condition_params`)."""
    declared = world_features(name).conditions
    if declared is None:
        return []
    return [
        key
        for key in CONDITION_KEYWORDS
        if key in params and key not in declared and params[key] != NEUTRAL[key]
    ]


def condition_params(name: str, params: dict[str, Any]) -> dict[str, Any]:
    """``params`` for the world ``name``: without the condition keywords it does not take
    (checked by :func:`refused_condition_keywords` to be neutral), so a world that takes no
    faults never sees ``action_fault``."""
    declared = world_features(name).conditions
    if declared is None:
        return dict(params)
    return {k: v for k, v in params.items() if k in declared or k not in CONDITION_KEYWORDS}
