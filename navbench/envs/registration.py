"""navbench's worlds in gymnasium's registry, and a view of that registry for navbench.

There is one environment registry: gymnasium's. ``import navbench`` registers navbench's worlds
(``navbench/IndoorNav-v0``, ``navbench/IndoorNavDynamic-v0``, ``navbench/IndoorNavMap-v0``),
each with a single-env entry point and a native vector entry point, so ``gym.make``,
``gym.make_vec``, ``gym.make("navbench:navbench/IndoorNav-v0")``, ``gym.register_envs(navbench)``
and rl-baselines3-zoo's ``--gym-packages navbench`` all work. Another package adds a world the
gymnasium way (``gym.register(id=..., vector_entry_point=...)`` when it is imported, then
``env.name: "its_module:its/Env-v0"`` or an id already registered), or through navbench's
``navbench.envs`` entry-point group (the entry point's name is the id, its object a vector-env
factory ``factory(num_envs=N, **params)``), which navbench feeds into gymnasium's registry.

navbench trains and evaluates on vector envs, so :data:`ENVS` lists the ids that have a vector
entry point. This module imports gymnasium only (not numpy's env code), so ``import navbench``
stays light.
"""

from __future__ import annotations

import importlib
import warnings
from collections.abc import Callable, Iterator
from importlib.metadata import entry_points
from typing import Any

import gymnasium as gym

from navbench.registry import Entry

NAMESPACE = "navbench"
#: navbench's own worlds: short name -> (single-env entry point, vector entry point, config).
WORLDS = {
    "IndoorNav-v0": (
        "navbench.envs.gym_env:IndoorNavEnv",
        "navbench.envs.gym_env:IndoorNavVectorEnv",
        "navbench.envs.config:IndoorNavConfig",
    ),
    "IndoorNavDynamic-v0": (
        "navbench.envs.dynamic_env:DynamicNavEnv",
        "navbench.envs.dynamic_env:DynamicNavVectorEnv",
        "navbench.envs.dynamic:DynamicNavConfig",
    ),
    "IndoorNavMap-v0": (
        "navbench.envs.mapworld.env:MapNavEnv",
        "navbench.envs.mapworld.env:MapNavVectorEnv",
        "navbench.envs.mapworld.config:MapNavConfig",
    ),
}
#: The world of IndoorNav-v0, whose static map the oracle plans on.
STATIC_WORLD = f"{NAMESPACE}/IndoorNav-v0"
PLUGIN_GROUP = "navbench.envs"


def register_envs() -> None:
    """Register navbench's worlds with gymnasium, and the ``navbench.envs`` plugins' worlds by
    their entry points' names (without importing them), so ``gym.make`` and
    ``gym.make_vec`` work for every one (idempotent)."""
    import functools

    for name, (single, vector, _) in WORLDS.items():
        env_id = f"{NAMESPACE}/{name}"
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=single, vector_entry_point=vector)
    for point in entry_points(group=PLUGIN_GROUP):
        if point.name not in gym.registry:
            single_env = functools.partial(plugin_single_env, point.value)
            gym.register(id=point.name, entry_point=single_env, vector_entry_point=point.value)


def plugin_single_env(vector_entry_point: str, **params: Any) -> gym.Env:  # type: ignore[type-arg]
    """The single env of a plugin world whose vector env is at ``vector_entry_point``
    (``"module:attr"``): the one its features declare, else navbench's adapter of one robot
    of its vector env (:class:`~navbench.envs.single.VectorAsSingleEnv`)."""
    from gymnasium.envs.registration import load_env_creator

    from navbench.envs.features import declared_features
    from navbench.envs.single import VectorAsSingleEnv

    factory = load_env_creator(vector_entry_point)
    declared = declared_features(factory).single_env
    if declared is not None:
        return load_env_creator(declared)(**params)
    return VectorAsSingleEnv(factory, **params)


def is_navbench_world(name: str) -> bool:
    """Whether ``name`` is one of navbench's own worlds (they take every ``env`` spec field)."""
    return resolve(name) in {f"{NAMESPACE}/{n}" for n in WORLDS}


def world_config(name: str) -> Any:
    """The parameter dataclass of one of navbench's worlds (None for another package's)."""
    short = resolve(name).removeprefix(f"{NAMESPACE}/")
    if short not in WORLDS:
        return None
    module, _, attr = WORLDS[short][2].partition(":")
    return getattr(importlib.import_module(module), attr)


class EnvRegistry:
    """The environments navbench can train on: gymnasium's registered ids that have a vector
    entry point, after navbench's worlds and its ``navbench.envs`` entry-point plugins are
    registered. A name is a gymnasium id (``navbench/IndoorNav-v0``), navbench's short name
    (``IndoorNav-v0``, as navbench 0.1's specs say), or ``module:id`` (the module is imported
    first, as in ``gym.make``)."""

    def __init__(self) -> None:
        self._plugins_loaded = False

    def resolve(self, name: str) -> str:
        """The gymnasium id ``name`` stands for; ``KeyError`` naming the known ids if none."""
        self._load_plugins()
        module, sep, env_id = name.rpartition(":")
        if sep:
            try:
                importlib.import_module(module)
            except ImportError as error:
                message = f"unknown environment {name!r}: cannot import {module} ({error})"
                raise KeyError(message) from None
            name = env_id
        if name not in gym.registry and f"{NAMESPACE}/{name}" in gym.registry:
            name = f"{NAMESPACE}/{name}"
        spec = gym.registry.get(name)
        if spec is None or spec.vector_entry_point is None:
            why = "has no vector entry point" if spec is not None else "is not registered"
            raise KeyError(
                f"unknown environment {name!r} ({why}); known: {', '.join(self.names()) or 'none'}"
            )
        return name

    def __contains__(self, name: object) -> bool:
        try:
            self.resolve(str(name))
        except KeyError:
            return False
        return True

    def names(self) -> list[str]:
        """The ids with a vector entry point, sorted, but gymnasium's own (CartPole is not a
        navigation world; it still resolves, and the contract check says what it lacks)."""
        self._load_plugins()
        return sorted(
            env_id
            for env_id, spec in gym.registry.items()
            if spec.vector_entry_point is not None
            and not str(spec.vector_entry_point).startswith("gymnasium.")
        )

    def entry(self, name: str) -> Entry[Callable[..., Any]]:
        """The id, its vector-env factory and a one-line description (the factory's docstring)."""
        env_id = self.resolve(name)
        factory = _vector_factory(env_id)
        doc = (getattr(factory, "__doc__", None) or "").strip().splitlines()
        return Entry(env_id, factory, doc[0] if doc else "")

    def get(self, name: str) -> Callable[..., Any]:
        """The vector-env factory of ``name``."""
        return self.entry(name).value

    def __iter__(self) -> Iterator[Entry[Callable[..., Any]]]:
        return iter([self.entry(name) for name in self.names()])

    def _load_plugins(self) -> None:
        """Check each ``navbench.envs`` plugin that :func:`register_envs` registered: a broken
        one is taken out of gymnasium's registry with a one-line warning; one whose id another
        world already has is skipped with one (the other world keeps the id)."""
        if self._plugins_loaded:
            return
        self._plugins_loaded = True
        register_envs()
        for point in entry_points(group=PLUGIN_GROUP):
            spec = gym.registry.get(point.name)
            if spec is not None and not _same_entry(spec.vector_entry_point, point.value):
                warnings.warn(
                    f"skipping env plugin {point.name!r} ({point.value}): the id is taken "
                    "(by navbench or another package); register it under another id",
                    stacklevel=3,
                )
                continue
            try:
                factory = point.load()
                if not callable(factory):
                    raise TypeError("not a callable vector-env factory")
            except Exception as error:  # a broken plugin must not break navbench
                warnings.warn(
                    f"skipping env plugin {point.name!r} ({point.value}): {error}", stacklevel=3
                )
                gym.registry.pop(point.name, None)
                continue


def _same_entry(registered: Any, declared: str) -> bool:
    """Whether gymnasium's vector entry point ``registered`` (a ``"module:attr"`` string or
    the object) is the entry point's ``declared`` ``"module:attr"`` (a plugin whose module
    also calls ``gym.register`` for its id is no conflict)."""
    if isinstance(registered, str):
        return registered == declared
    where = f"{getattr(registered, '__module__', '')}:{getattr(registered, '__qualname__', '')}"
    return where == declared


def _vector_factory(env_id: str) -> Callable[..., Any]:
    entry = gym.registry[env_id].vector_entry_point
    if callable(entry):
        return entry
    from gymnasium.envs.registration import load_env_creator

    return load_env_creator(str(entry))


#: The environment registry navbench uses (a view of gymnasium's).
ENVS = EnvRegistry()


def resolve(name: str) -> str:
    """The gymnasium id that ``name`` stands for (see :class:`EnvRegistry`)."""
    return ENVS.resolve(name)


def make(name: str, num_envs: int = 1, **params: Any) -> gym.vector.VectorEnv:
    """A registered environment as a native vector env of ``num_envs`` robots (gymnasium's
    ``make_vec`` with ``vectorization_mode="vector_entry_point"``)."""
    return gym.make_vec(
        resolve(name), num_envs=num_envs, vectorization_mode="vector_entry_point", **params
    )


def register(name: str, factory: Callable[..., Any], description: str = "") -> None:
    """Register a vector-env ``factory`` (called as ``factory(num_envs=N, **params)``) with
    gymnasium under the id ``name`` (``description`` is kept for navbench 0.1's signature;
    ``navbench list envs`` shows the factory's docstring)."""
    del description
    gym.register(id=name, vector_entry_point=factory)


register_envs()  # whoever imports this module first (see navbench.gym_registration)
