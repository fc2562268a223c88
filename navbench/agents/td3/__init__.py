"""TD3 and its special cases DDPG and DL-DDPG: one update rule (:mod:`.population`) and the
settings that pick the variant (:mod:`.config`)."""

from navbench.agents.td3.config import DDPG_SETTINGS, DL_DEFAULTS, PAPER, TD3Config
from navbench.agents.td3.population import TD3Population

__all__ = ["DDPG_SETTINGS", "DL_DEFAULTS", "PAPER", "TD3Config", "TD3Population"]
