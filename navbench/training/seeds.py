"""The scenario seeds of training robots (see :mod:`navbench.envs.seeds` for the held-out
ones)."""

from __future__ import annotations

from navbench.agents.common.seeding import ENV_BASE, derived_seed
from navbench.envs.seeds import TRAINING_SEED_FLOOR


def training_env_seed(seed: int, robot: int) -> int:
    """Scenario seed of training robot ``robot`` of the agent seeded ``seed`` (always
    >= :data:`~navbench.envs.seeds.TRAINING_SEED_FLOOR`)."""
    return TRAINING_SEED_FLOOR | derived_seed(seed, ENV_BASE + robot)
