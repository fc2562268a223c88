"""Navigation agents: the algorithm registry, learning algorithms and non-learning baselines.

``ALGOS`` maps a name to an :class:`AlgoSpec`. A learning algorithm's spec builds its
:class:`~navbench.algos.config.AgentConfig` from keyword overrides; a baseline's spec builds a
controller (observations -> actions) from the environment's configuration. Other packages add
algorithms through the ``navbench.algos`` entry-point group (the object is an ``AlgoSpec``).
Importing this package does not import torch.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from navbench.algos.config import PAPER, AgentConfig, td3_config
from navbench.algos.ddpg import ddpg_config
from navbench.algos.dl_ddpg import dl_ddpg_config
from navbench.registry import Registry

__all__ = ["ALGOS", "PAPER", "AgentConfig", "AlgoSpec", "register"]


@dataclass(frozen=True)
class AlgoSpec:
    """How to build an algorithm.

    Attributes:
        make_config: ``(base, **overrides) -> AgentConfig`` for a learning algorithm, else None.
        make_controller: ``(env_config) -> callable(obs) -> actions`` for a baseline, else None.
    """

    make_config: Callable[..., AgentConfig] | None = None
    make_controller: Callable[[Any], Callable[[Any], Any]] | None = None

    @property
    def learning(self) -> bool:
        """Whether the algorithm trains (as opposed to a fixed controller)."""
        return self.make_config is not None


#: The algorithm registry.
ALGOS: Registry[AlgoSpec] = Registry("algorithm", "navbench.algos")


def register(name: str, spec: AlgoSpec, description: str = "") -> None:
    """Register an algorithm under ``name``."""
    ALGOS.register(name, spec, description)


def _reactive(env_config: Any) -> Callable[[Any], Any]:
    from navbench.algos.reactive import ReactiveController

    return ReactiveController(env_config)


register("ddpg", AlgoSpec(make_config=ddpg_config), "DDPG: one critic, no smoothing, no delay")
register(
    "dl-ddpg",
    AlgoSpec(make_config=dl_ddpg_config),
    "DL-DDPG: DDPG whose replay perturbs s and s' with Gaussian noise (noise_std 0.05)",
)
register(
    "td3",
    AlgoSpec(make_config=td3_config),
    "TD3: twin critics, clipped target smoothing, delayed actor",
)


def _oracle(env_config: Any) -> Callable[[Any], Any]:
    from navbench.algos.oracle import OracleController

    return OracleController(env_config)


register(
    "oracle",
    AlgoSpec(make_controller=_oracle),
    "baseline: sees the whole map; follows the shortest collision-free path (grid Dijkstra)",
)
register(
    "reactive",
    AlgoSpec(make_controller=_reactive),
    "baseline: steer toward the goal through the most open ray (no learning)",
)
