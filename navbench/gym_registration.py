"""Registering navbench's worlds with gymnasium on ``import navbench``, without importing it.

``import navbench`` must make ``gym.make("navbench/IndoorNav-v0")`` work (as ale_py and
gymnasium_robotics do) but must not pay gymnasium's import when only the CLI's ``--help`` runs.
So: if gymnasium is already imported, the worlds are registered at once; otherwise a one-shot
import hook registers them right after gymnasium's own import finishes, whoever imports it.
Stdlib only.
"""

from __future__ import annotations

import importlib.abc
import importlib.machinery
import importlib.util
import sys
from types import ModuleType
from typing import Any


def _register() -> None:
    partial = sys.modules.get("navbench.envs.registration")
    if partial is not None and not hasattr(partial, "register_envs"):
        return  # that module imported gymnasium and registers the worlds when it finishes
    from navbench.envs.registration import register_envs

    register_envs()


class _AfterGymnasiumImport(importlib.abc.MetaPathFinder):
    """Finds nothing itself; wraps gymnasium's loader so that registration follows its
    execution, then removes itself."""

    def find_spec(self, name: str, path: Any = None, target: ModuleType | None = None) -> Any:
        if name != "gymnasium":
            return None
        sys.meta_path.remove(self)
        spec = importlib.util.find_spec(name)
        if spec is None or spec.loader is None:
            return spec
        run = spec.loader.exec_module

        def exec_module(module: ModuleType) -> None:
            run(module)
            _register()

        spec.loader.exec_module = exec_module  # type: ignore[method-assign]
        return spec


def register_when_gymnasium_loads() -> None:
    """Register navbench's worlds now if gymnasium is imported, else right after it is."""
    if "gymnasium" in sys.modules:
        _register()
    elif not any(isinstance(f, _AfterGymnasiumImport) for f in sys.meta_path):
        sys.meta_path.insert(0, _AfterGymnasiumImport())
