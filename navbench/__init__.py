"""navbench: an experiment manager and benchmark for deep-RL indoor robot navigation.

``import navbench`` registers navbench's worlds with gymnasium (``navbench/IndoorNav-v0``,
``navbench/IndoorNavDynamic-v0``: ``gym.make`` and ``gym.make_vec`` then work, as do
``gym.register_envs(navbench)`` and ``gym.make("navbench:navbench/IndoorNav-v0")``) and stays
light otherwise (gymnasium itself is imported only when something uses it: see
:mod:`navbench.gym_registration`); ``navbench.load_policy`` imports torch when first used.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from navbench.gym_registration import register_when_gymnasium_loads

__version__ = "0.3.0"
__all__ = ["__version__", "load_policy"]

register_when_gymnasium_loads()

if TYPE_CHECKING:
    from navbench.training.checkpoints import load_policy


def __getattr__(name: str) -> Any:
    if name == "load_policy":
        from navbench.training.checkpoints import load_policy

        return load_policy
    raise AttributeError(f"module 'navbench' has no attribute {name!r}")
