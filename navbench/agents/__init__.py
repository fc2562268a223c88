"""Navigation agents: the algorithm registry, learning algorithms and non-learning baselines.

``ALGOS`` maps a name to an :class:`AlgoSpec`: a learning algorithm names its config class and
its population class (:class:`~navbench.agents.interface.Population`); a baseline names a
controller factory. Adding an algorithm is one new module or package and one ``register`` call
(here, or in another package through the ``navbench.algos`` entry-point group). Importing this
package does not import torch.

Layout: :mod:`.interface` (what the trainer needs), :mod:`.registry`, :mod:`.common` (stacked
networks, Adam, replay with replay noise, per-agent random streams, the off-policy config),
:mod:`.td3` (TD3, DDPG, DL-DDPG), :mod:`.sac`, :mod:`.baselines` (oracle, reactive) and
:mod:`.policy` (a trained actor, runnable on its own).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from navbench.agents.registry import ALGOS, AlgoSpec, register, variant_label
from navbench.agents.sac.config import SACConfig
from navbench.agents.td3.config import DDPG_SETTINGS, DL_DEFAULTS, PAPER, TD3Config

__all__ = ["ALGOS", "PAPER", "AlgoSpec", "SACConfig", "TD3Config", "register", "variant_label"]


def _oracle(env_config: Any) -> Callable[[Any], Any]:
    from navbench.agents.baselines.oracle import OracleController

    return OracleController(env_config)


def _reactive(env_config: Any) -> Callable[[Any], Any]:
    from navbench.agents.baselines.reactive import ReactiveController

    return ReactiveController(env_config)


# population classes by import path: building one imports torch, listing algorithms does not
_TD3 = "navbench.agents.td3.population:TD3Population"
_SAC = "navbench.agents.sac.population:SACPopulation"
register(
    "td3", AlgoSpec("TD3: twin critics, clipped target smoothing, delayed actor", TD3Config, _TD3)
)
register(
    "dl-td3",
    AlgoSpec(
        "DL-TD3: TD3 whose replay perturbs s and s' (noise_std 0.05)", TD3Config, _TD3, DL_DEFAULTS
    ),
)
register(
    "ddpg",
    AlgoSpec(
        "DDPG: TD3 with one critic, no smoothing, no delay", TD3Config, _TD3, fixed=DDPG_SETTINGS
    ),
)
register(
    "dl-ddpg",
    AlgoSpec(
        "DL-DDPG (the paper's): DDPG whose replay perturbs s and s' (noise_std 0.05)",
        TD3Config,
        _TD3,
        DL_DEFAULTS,
        DDPG_SETTINGS,
    ),
)
register(
    "sac", AlgoSpec("SAC: squashed Gaussian actor, twin critics, learned entropy", SACConfig, _SAC)
)
register(
    "dl-sac",
    AlgoSpec(
        "DL-SAC: SAC whose replay perturbs s and s' (noise_std 0.05)", SACConfig, _SAC, DL_DEFAULTS
    ),
)
register(
    "oracle",
    AlgoSpec(
        "baseline: sees the whole map; follows the shortest collision-free path (grid Dijkstra)",
        make_controller=_oracle,
    ),
)
register(
    "reactive",
    AlgoSpec(
        "baseline: steer toward the goal through the most open ray (no learning)",
        make_controller=_reactive,
    ),
)
