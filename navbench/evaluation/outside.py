"""Agents navbench did not train, as controllers for its held-out scenarios.

- A Stable-Baselines3 model file (``.zip``, any continuous-action algorithm: TD3, DDPG, SAC,
  PPO, A2C): its algorithm is read from the file (the policy class's module, TD3's settings
  telling DDPG apart), it acts with ``model.predict(obs, deterministic=True)``. Needs
  ``stable-baselines3`` installed.
- A Python callable named ``module:function`` (observations ``(N, 16)`` -> actions
  ``(N, 2)`` in [-1, 1]); the module is found as ``python -m`` finds one: in the current
  folder first, then on ``PYTHONPATH`` and the installed packages.

Each becomes one agent of an :class:`~navbench.evaluation.targets.EvaluationTarget` with no
seed, recorded like a baseline in an MLflow run of its own (kind ``external``).
"""

from __future__ import annotations

import contextlib
import importlib
import json
import os
import sys
import zipfile
from collections.abc import Callable
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
from numpy.typing import NDArray

SB3_ALGORITHMS = ("td3", "sac", "ppo", "a2c", "ddpg")


class SB3Controller:
    """A Stable-Baselines3 model as a navbench controller (deterministic actions)."""

    def __init__(self, model: Any, algo: str) -> None:
        self.model = model
        self.algo = algo

    def __call__(self, obs: NDArray[Any]) -> NDArray[np.float32]:
        """Actions ``(N, act_dim)`` for observations ``(N, obs_dim)``."""
        action, _ = self.model.predict(np.asarray(obs, dtype=np.float32), deterministic=True)
        return np.asarray(action, dtype=np.float32).reshape(len(obs), -1)


def sb3_algorithm(path: Path) -> str:
    """The Stable-Baselines3 algorithm that saved ``path`` (lower case, e.g. ``td3``); raises
    ``ValueError`` naming the file when it is not an SB3 model of a supported algorithm."""
    try:
        with zipfile.ZipFile(path) as archive:
            data = json.loads(archive.read("data"))
        module = data["policy_class"]["__module__"]
    except (zipfile.BadZipFile, KeyError, ValueError, TypeError) as error:
        raise ValueError(f"{path}: not a Stable-Baselines3 model file ({error})") from None
    family = module.split(".")[1] if module.startswith("stable_baselines3.") else ""
    if family == "td3" and data.get("policy_delay") == 1 and data.get("target_noise_clip") == 0:
        family = "ddpg"  # SB3 writes DDPG as TD3 with these settings
    if family not in SB3_ALGORITHMS:
        raise ValueError(
            f"{path}: a Stable-Baselines3 model of {module!r}; navbench evaluates "
            f"{', '.join(SB3_ALGORITHMS)} (continuous actions)"
        )
    return family


def load_sb3(path: Path) -> SB3Controller:
    """The SB3 model at ``path`` as a controller; ``ValueError`` (one line) when SB3 is
    missing or the file is not a model."""
    algo = sb3_algorithm(path)
    try:
        import stable_baselines3
    except ImportError:
        raise ValueError(
            f"{path}: evaluating a Stable-Baselines3 model needs stable-baselines3 "
            "(pip install stable-baselines3)"
        ) from None
    model = getattr(stable_baselines3, algo.upper()).load(str(path), device="cpu")
    return SB3Controller(model, algo)


def load_callable(name: str) -> Callable[[NDArray[Any]], NDArray[Any]]:
    """The callable ``module:function``; ``ValueError`` naming what cannot be found."""
    module_name, _, attribute = name.partition(":")
    try:
        module = import_from_here(module_name)
    except ImportError as error:
        raise ValueError(f"{name}: cannot import {module_name} ({error})") from None
    function = module
    for part in attribute.split("."):
        function = getattr(function, part, None)
        if function is None:
            raise ValueError(f"{name}: {module_name} has no {attribute}")
    if not callable(function):
        raise ValueError(f"{name}: {attribute} is not callable")
    return function  # type: ignore[return-value]


def import_from_here(module_name: str) -> ModuleType:
    """Import ``module_name`` with the current folder at the front of ``sys.path`` for that
    import only, as ``python -m`` would find it (the ``navbench`` script's own ``sys.path``
    starts with its bin folder, not the current one)."""
    here = os.getcwd()
    sys.path.insert(0, here)
    try:
        return importlib.import_module(module_name)
    finally:
        with contextlib.suppress(ValueError):
            sys.path.remove(here)  # the first occurrence: the one put there above


def looks_like_callable(target: str) -> bool:
    """Whether ``target`` is written ``module:function`` (not ``latest:<run name>``)."""
    module, sep, attribute = target.partition(":")
    dotted = module.replace(".", "").replace("_", "")
    return bool(sep) and module != "latest" and dotted.isalnum() and bool(attribute)
