"""The algorithm registry: a name -> :class:`AlgoSpec`, open to plugin packages.

A learning algorithm is registered with its config class (a pydantic model, see
:mod:`navbench.agents.common.config`) and its population class (see
:class:`navbench.agents.interface.Population`); a variant of another algorithm (DDPG of TD3,
DL-DDPG of DDPG) is the same classes with other ``defaults`` and ``fixed`` settings. A baseline
is registered with a controller factory. Other packages add algorithms through the
``navbench.algos`` entry-point group; the entry point's object is an :class:`AlgoSpec` and its
``description`` is what ``navbench list algos`` shows.
"""

from __future__ import annotations

import importlib
import inspect
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from navbench.registry import Registry

#: The spec key of replay noise (``algo.noise_std``, ``--noise-std``) and its config field.
NOISE_KEY, NOISE_FIELD = "noise_std", "replay_noise_std"
#: The spec keys of the replay-noise options (``algo.noise_std``, ``algo.noise_target``,
#: ``algo.noise_clipped``) by config field: the spec names them without ``replay_``.
NOISE_KEYS = {
    NOISE_FIELD: NOISE_KEY,
    "replay_noise_target": "noise_target",
    "replay_noise_clipped": "noise_clipped",
}
#: The tag of a training run saying what its replay noise perturbs when not every component
#: unclipped (:func:`noise_kind`).
NOISE_KIND_TAG = "replay_noise_kind"


def spec_key(field: str) -> str:
    """The key a run spec's ``algo:`` section gives config field ``field``."""
    return NOISE_KEYS.get(field, field)


def config_field(key: str) -> str:
    """The config field of the ``algo:`` section's key ``key`` (inverse of :func:`spec_key`)."""
    return next((field for field, k in NOISE_KEYS.items() if k == key), key)


@dataclass(frozen=True)
class AlgoSpec:
    """How to build an algorithm.

    Attributes:
        description: one line for ``navbench list algos``.
        config: the learning algorithm's config model (pydantic), None for a baseline.
        population: the class of K agents trained together (a
            :class:`~navbench.agents.interface.Population`), or its import path
            ``"package.module:Class"`` (imported when first built, as gymnasium's entry points).
        defaults: config values this algorithm starts from instead of the config's defaults
            (a user may still change them), e.g. DL-DDPG's replay noise 0.05.
        fixed: config values that define this algorithm (a user may not change them), e.g.
            DDPG's single critic.
        make_controller: ``(env_config) -> callable(obs) -> actions`` for a baseline.
    """

    description: str = ""
    config: type[Any] | None = None
    population: type[Any] | str | None = None
    defaults: Mapping[str, Any] = field(default_factory=dict)
    fixed: Mapping[str, Any] = field(default_factory=dict)
    make_controller: Callable[[Any], Callable[[Any], Any]] | None = None

    @property
    def learning(self) -> bool:
        """Whether the algorithm trains (as opposed to a fixed controller)."""
        return self.config is not None

    @property
    def replay_noise(self) -> float | None:
        """The default replay-noise std (None: the algorithm has no replay noise option)."""
        if self.config is None or NOISE_FIELD not in self.config.model_fields:
            return None
        default = self.config.model_fields[NOISE_FIELD].default
        return float({NOISE_FIELD: default, **self.defaults, **self.fixed}[NOISE_FIELD])

    def population_class(self) -> type[Any]:
        """The population class (imported now if registered by its path)."""
        if self.population is None:
            raise ValueError("this algorithm is a baseline and has no population")
        if not isinstance(self.population, str):
            return self.population
        module, _, name = self.population.partition(":")
        return getattr(importlib.import_module(module), name)

    def build_population(
        self, configs: Any, seeds: Any, obs_dim: int, act_dim: int, device: str = "cpu"
    ) -> Any:
        """The population of ``configs`` and ``seeds`` on ``device``; ``TypeError`` if the
        registered class does not meet :class:`~navbench.agents.interface.Population`, or
        takes no ``device`` argument and ``device`` is not the CPU."""
        from navbench.agents.interface import Population

        cls = self.population_class()
        if device == "cpu":  # a plugin's class need not know about devices
            population = cls(list(configs), list(seeds), obs_dim, act_dim)
        elif "device" in inspect.signature(cls).parameters:
            population = cls(list(configs), list(seeds), obs_dim, act_dim, device=device)
        else:
            raise TypeError(f"{cls.__name__} trains on the CPU only (no device argument)")
        if not isinstance(population, Population):
            missing = [name for name in _POPULATION_MEMBERS if not hasattr(population, name)]
            raise TypeError(
                f"{type(population).__name__} is not a navbench Population "
                f"(missing: {', '.join(missing)})"
            )
        return population

    def make_config(self, **overrides: Any) -> Any:
        """The algorithm's config: the config class's defaults, then ``defaults``, then
        ``overrides`` (validated); ``ValueError`` if an override changes a ``fixed`` value."""
        if self.config is None:
            raise ValueError("this algorithm is a baseline and has no hyperparameters")
        for name, value in overrides.items():
            if name in self.fixed and value != self.fixed[name]:
                raise ValueError(f"{name}: fixed at {self.fixed[name]!r} by this algorithm")
        return self.config.model_validate({**self.defaults, **overrides, **self.fixed})


_POPULATION_MEMBERS = (
    "act",
    "store",
    "ready",
    "learn",
    "architecture",
    "actor_weights",
    "state_dict",
    "load_state_dict",
    "configs",
    "seeds",
    "config_class",
)

#: The algorithm registry.
ALGOS: Registry[AlgoSpec] = Registry(
    "algorithm", "navbench.algos", accepts=lambda value: isinstance(value, AlgoSpec)
)


def register(name: str, spec: AlgoSpec, description: str | None = None) -> AlgoSpec:
    """Register an algorithm under ``name`` (``description`` defaults to the spec's); returns
    the spec."""
    return ALGOS.register(name, spec, spec.description if description is None else description)


def variant_label(algo: str, config: Any) -> str:
    """What a run of ``algo`` with ``config`` is called in run names and report rows: the
    name, with ``dl-`` when replay noise is on (``td3`` at noise 0.05 is ``dl-td3``) and
    ``-noise<std>`` when the noise is not the DL default 0.05, then what it perturbs when not
    every component (:func:`noise_kind`, e.g. ``dl-td3-noise0.02-rays-clipped``); ``dl-ddpg``
    without noise is ``ddpg``; an algorithm named ``module:attr`` is called ``attr``."""
    from navbench.agents.common.config import DEFAULT_REPLAY_NOISE_STD

    noise = float(getattr(config, NOISE_FIELD, 0.0) or 0.0)
    base = algo.rpartition(":")[2].removeprefix("dl-")  # module:attr is called attr
    if noise == 0.0:
        return base
    suffix = "" if noise == DEFAULT_REPLAY_NOISE_STD else f"-noise{noise:g}"
    kind = noise_kind(config)
    return f"dl-{base}{suffix}{'-' + kind if kind else ''}"


def noise_kind(config: Any) -> str:
    """What a config's replay noise perturbs, as run names and report rows say it: "" for
    every component unclipped (the paper's reading), else ``rays``, ``all`` or ``obs<i>+<j>``
    (the indices), with ``-clipped`` when perturbed components are clipped."""
    target = getattr(config, "replay_noise_target", "all")
    clipped = bool(getattr(config, "replay_noise_clipped", False))
    if target == "all" and not clipped:
        return ""
    named = target if isinstance(target, str) else "obs" + "+".join(str(i) for i in target)
    return f"{named}-clipped" if clipped else named
