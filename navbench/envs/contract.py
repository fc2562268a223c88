"""What navbench needs from an environment, as a typed interface, and a check of it.

The trainer, the evaluator, the plots and the oracle use a *vector* env (gymnasium's
``VectorEnv``, made with ``vectorization_mode="vector_entry_point"``) of N robots with:

- ``single_observation_space`` and ``single_action_space``: ``Box`` spaces; actions in
  [-1, 1];
- ``autoreset_mode`` accepted as a keyword (``"SameStep"`` for training: a finished robot's
  last observation in ``info["final_obs"]``, an ``(N, obs_dim)`` array valid where
  ``info["_final_obs"]``, and its info in ``info["final_info"]``; ``"Disabled"`` for
  evaluation, with ``reset(options={"reset_mask": mask})``); ``reset(seed=[s_0, ...])`` seeds
  robot i with ``s_i``, so a scenario is fixed by its seed;
- per-robot info arrays: ``steps`` (int), ``is_success`` and ``collision`` (bool),
  ``position`` ``(N, 2)`` in m, ``clearance`` in m, ``reward_terms`` (a dict of ``(N,)``
  arrays whose sum is the reward);
- ``config.dt`` (s per step), ``core.position`` and ``core.goal`` ``(N, 2)`` in m;
- ``state_dict()`` / ``load_state_dict()``: the complete state, so a training resumes exactly.

navbench's worlds meet it (``navbench/IndoorNav-v0``, ``navbench/IndoorNavDynamic-v0``);
:func:`check_env_contract` says what another environment lacks before anything is trained,
and what it declares in its features (:mod:`navbench.envs.features`) but does not do.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

_ATTRIBUTES = (
    "num_envs",
    "single_observation_space",
    "single_action_space",
    "config",
    "core",
    "state_dict",
    "load_state_dict",
)
#: Per-robot info keys every step must carry.
INFO_KEYS = ("steps", "is_success", "collision", "position", "clearance", "reward_terms")


@runtime_checkable
class NavCore(Protocol):
    """The simulator state the evaluator and the oracle read: ``(N, 2)`` arrays in m."""

    position: NDArray[np.float64]
    goal: NDArray[np.float64]


@runtime_checkable
class NavVectorEnv(Protocol):
    """A navigation vector env as navbench uses it (see the module docstring)."""

    num_envs: int
    single_observation_space: Any
    single_action_space: Any
    config: Any
    core: NavCore

    def reset(
        self, *, seed: Any = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        """Observations ``(N, obs_dim)`` and per-robot info arrays."""
        ...

    def step(self, actions: NDArray[Any]) -> tuple[Any, Any, Any, Any, dict[str, Any]]:
        """``(obs, reward, terminated, truncated, info)`` for actions ``(N, act_dim)``."""
        ...

    def state_dict(self) -> dict[str, Any]:
        """The complete state (for exact resume)."""
        ...

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore what :meth:`state_dict` returned."""
        ...


class EnvContractError(ValueError):
    """An environment lacks what navbench needs; the message names every missing part."""


def contract_gaps(env: Any) -> list[str]:
    """What ``env`` (a freshly made vector env of at least 2 robots, ``autoreset_mode=
    "SameStep"``) lacks of the contract, after one reset and one step; empty if nothing."""
    gaps = [name for name in _ATTRIBUTES if not hasattr(env, name)]
    if not hasattr(getattr(env, "config", None), "dt"):
        gaps.append("config.dt")
    core = getattr(env, "core", None)
    gaps += [f"core.{name}" for name in ("position", "goal") if not hasattr(core, name)]
    if gaps:
        return gaps
    from navbench.envs.mapworld.occupancy import MapError

    try:
        env.reset(seed=list(range(env.num_envs)))
        actions = np.zeros((env.num_envs, *env.single_action_space.shape), dtype=np.float32)
        info = env.step(actions)[4]
    except MapError:
        raise  # a map too small for its episodes: its own line names the file and the fix
    except Exception as error:
        return [f"reset(seed=[...]) then step(zeros) ({type(error).__name__}: {error})"]
    gaps += [f"info[{key!r}]" for key in INFO_KEYS if key not in info]
    if "reward_terms" in info and not isinstance(info["reward_terms"], dict):
        gaps.append("info['reward_terms'] as a dict of arrays")
    return gaps


def check_env_contract(name: str, params: dict[str, Any] | None = None) -> None:
    """Raise :class:`EnvContractError` (one line naming what is missing) unless the registered
    env ``name`` built with ``params`` meets navbench's contract."""
    from navbench.envs.mapworld.occupancy import MapError
    from navbench.envs.registration import make

    try:
        env = make(name, num_envs=2, autoreset_mode="SameStep", **(params or {}))
    except MapError:
        raise  # a bad map: its own line names the file and the fix
    except Exception as error:
        raise EnvContractError(
            f"env.name: {name} cannot be built as a navbench vector env "
            f"(num_envs=2, autoreset_mode='SameStep'): {type(error).__name__}: {error}"
        ) from None
    gaps = contract_gaps(env) or feature_gaps(name, params or {})
    if gaps:
        raise EnvContractError(
            f"env.name: {name} does not meet navbench's environment contract "
            f"(docs/environment.md); missing: {', '.join(gaps)}"
        )


#: Non-neutral values that probe the declared condition keywords (a fault's mode and
#: probability together), by the keyword that names the probe.
_PROBES: dict[str, dict[str, Any]] = {
    "action_fault": {"action_fault": "runaway", "action_fault_prob": 0.1},
    "sensor_noise_std": {"sensor_noise_std": 0.05},
}


def feature_gaps(name: str, params: dict[str, Any]) -> list[str]:
    """What the world ``name`` declares in its features but does not do: a condition keyword
    it refuses, a static map without ``core.obstacles`` / ``start`` / ``goal``, a scene
    without a single env that has ``trace()``; empty if nothing."""
    from navbench.envs.features import world_features
    from navbench.envs.registration import make

    features = world_features(name)
    gaps = []
    for key, probe in _PROBES.items():
        if not set(probe) & set(features.conditions or ()):
            continue
        try:
            env = make(name, num_envs=2, autoreset_mode="SameStep", **{**params, **probe})
            env.reset(seed=[0, 1])
            env.step(np.zeros((2, *env.single_action_space.shape), dtype=np.float32))
            env.close()
        except Exception as error:
            gaps.append(f"condition {key} (declared; {type(error).__name__}: {error})")
    if features.static_map:
        env = make(name, num_envs=2, autoreset_mode="SameStep", **params)
        env.reset(seed=[0, 1])
        needs = ("obstacles", "start", "goal")
        gaps += [f"core.{k} (declared: a static map)" for k in needs if not hasattr(env.core, k)]
        env.close()
    if features.scene:
        import gymnasium as gym

        from navbench.envs.registration import resolve

        single = gym.make(resolve(name), **params).unwrapped
        if not callable(getattr(single, "trace", None)):
            gaps.append("a single env with trace() (declared: a scene)")
        single.close()
    return gaps
