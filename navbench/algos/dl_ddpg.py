"""DL-DDPG ("disturb learning" DDPG, the paper's method): DDPG whose replay buffer adds Gaussian
noise of std ``replay_noise_std`` (default 0.05) to the state s and the next state s' of every
transition as it is stored, so that the agent learns under perception error. Actions, rewards
and done flags are stored untouched. The perturbation lives in
:class:`~navbench.algos.replay.PopulationReplay`; the update is DDPG's."""

from __future__ import annotations

from typing import Any

from navbench.algos.config import PAPER, AgentConfig
from navbench.algos.ddpg import DDPG_SETTINGS

#: DL-DDPG's default perturbation std (in observation units, which lie in [0, 1] or [-1, 1]).
DEFAULT_NOISE_STD = 0.05


def dl_ddpg_config(base: AgentConfig = PAPER, **changes: Any) -> AgentConfig:
    """``base`` turned into a DL-DDPG agent (plus ``changes``, e.g. ``replay_noise_std``)."""
    settings = {"replay_noise_std": DEFAULT_NOISE_STD, **changes, **DDPG_SETTINGS}
    return base.with_(**settings)
