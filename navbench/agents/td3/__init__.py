"""TD3 and its special cases DDPG and DL-DDPG: one update rule
(:class:`navbench.agents.td3.population.TD3Population`) and the settings that pick the variant
(:mod:`navbench.agents.td3.config`). Importing this package does not import torch."""

from navbench.agents.td3.config import DDPG_SETTINGS, DL_DEFAULTS, PAPER, TD3Config

__all__ = ["DDPG_SETTINGS", "DL_DEFAULTS", "PAPER", "TD3Config"]
