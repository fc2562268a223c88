"""Per-agent random streams derived from one integer seed.

Every random draw an agent makes comes from generators derived from its own seed and a fixed
purpose, so agent ``k`` of a population behaves exactly like a lone agent with the same seed,
whatever the other agents do.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import torch

#: Purposes of an agent's streams (an algorithm may add its own from 4 up, below ENV_BASE).
INIT, ACT, REPLAY, TARGET = 0, 1, 2, 3
#: Environment robots of an agent draw their scenario seeds from purpose ENV_BASE + robot
#: (see :func:`navbench.evaluation.seeds.training_env_seed`).
ENV_BASE = 1000


def derived_seed(seed: int, purpose: int) -> int:
    """A 63-bit integer seed for ``(seed, purpose)`` (SeedSequence mixing)."""
    return int(np.random.SeedSequence([seed, purpose]).generate_state(1, dtype=np.uint64)[0] >> 1)


def torch_generator(seed: int, purpose: int) -> torch.Generator:
    """A CPU ``torch.Generator`` seeded for ``(seed, purpose)``."""
    import torch

    return torch.Generator().manual_seed(derived_seed(seed, purpose))
