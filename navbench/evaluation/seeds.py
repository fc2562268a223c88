"""Scenario seeds (navbench 0.2's module): the held-out ones are
:mod:`navbench.envs.seeds`', the training robots' :mod:`navbench.training.seeds`'."""

from __future__ import annotations

from navbench.envs.seeds import (
    EVALUATION_SEED_BASE,
    TRAINING_SEED_FLOOR,
    VALIDATION_SEED_BASE,
    evaluation_seeds,
)
from navbench.training.seeds import training_env_seed

__all__ = [
    "EVALUATION_SEED_BASE",
    "TRAINING_SEED_FLOOR",
    "VALIDATION_SEED_BASE",
    "evaluation_seeds",
    "training_env_seed",
]
