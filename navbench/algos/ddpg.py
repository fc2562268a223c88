"""DDPG (Lillicrap et al., 2016) as the special case of :mod:`navbench.algos.td3`: one critic,
no target-policy smoothing, actor and targets updated at every critic update."""

from __future__ import annotations

from typing import Any

from navbench.algos.config import PAPER, AgentConfig

#: The settings that turn the TD3 update into DDPG's.
DDPG_SETTINGS: dict[str, Any] = {"n_critics": 1, "policy_noise": 0.0, "policy_delay": 1}


def ddpg_config(base: AgentConfig = PAPER, **changes: Any) -> AgentConfig:
    """``base`` turned into a DDPG agent (plus ``changes``); no replay perturbation."""
    return base.with_(**{"replay_noise_std": 0.0, **changes, **DDPG_SETTINGS})
