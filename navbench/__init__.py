"""navbench: an experiment manager and benchmark for deep-RL indoor robot navigation.

``import navbench`` stays light; ``navbench.load_policy`` imports torch when first used.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"
__all__ = ["__version__", "load_policy"]

if TYPE_CHECKING:
    from navbench.training.checkpoints import load_policy


def __getattr__(name: str) -> Any:
    if name == "load_policy":
        from navbench.training.checkpoints import load_policy

        return load_policy
    raise AttributeError(f"module 'navbench' has no attribute {name!r}")
