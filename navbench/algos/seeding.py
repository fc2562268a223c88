"""Per-agent random streams derived from one integer seed.

Every random draw an agent makes comes from generators derived from its own seed and a fixed
purpose, so agent ``k`` of a population behaves exactly like a lone agent with the same seed,
whatever the other agents do.
"""

from __future__ import annotations

import numpy as np
import torch

#: Purposes of an agent's streams.
INIT, ACT, REPLAY, TARGET = 0, 1, 2, 3
#: Environment robots of an agent draw their scenario seeds from purpose ENV_BASE + robot.
ENV_BASE = 1000
#: Training robots' scenario seeds are >= this; held-out seeds (evaluation, validation) are
#: below it, so the two never coincide.
TRAINING_SEED_FLOOR = 1 << 62
#: First scenario seed of the held-out evaluation scenarios (scenario i has seed base + i).
EVALUATION_SEED_BASE = 1_000_000_000
#: First scenario seed of the validation scenarios used during training.
VALIDATION_SEED_BASE = 2_000_000_000


def derived_seed(seed: int, purpose: int) -> int:
    """A 63-bit integer seed for ``(seed, purpose)`` (SeedSequence mixing)."""
    return int(np.random.SeedSequence([seed, purpose]).generate_state(1, dtype=np.uint64)[0] >> 1)


def training_env_seed(seed: int, robot: int) -> int:
    """Scenario seed of training robot ``robot`` of the agent seeded ``seed`` (always
    >= :data:`TRAINING_SEED_FLOOR`)."""
    return TRAINING_SEED_FLOOR | derived_seed(seed, ENV_BASE + robot)


def torch_generator(seed: int, purpose: int) -> torch.Generator:
    """A CPU ``torch.Generator`` seeded for ``(seed, purpose)``."""
    return torch.Generator().manual_seed(derived_seed(seed, purpose))
