"""Per-agent random streams derived from one integer seed.

Every random draw an agent makes comes from generators derived from its own seed and a fixed
purpose, so agent ``k`` of a population behaves exactly like a lone agent with the same seed,
whatever the other agents do.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import torch
    from torch import Tensor

#: Purposes of an agent's streams (an algorithm may add its own from 4 up, below ENV_BASE).
INIT, ACT, REPLAY, TARGET = 0, 1, 2, 3
#: Environment robots of an agent draw their scenario seeds from purpose ENV_BASE + robot
#: (see :func:`navbench.training.seeds.training_env_seed`).
ENV_BASE = 1000


def derived_seed(seed: int, purpose: int) -> int:
    """A 63-bit integer seed for ``(seed, purpose)`` (SeedSequence mixing)."""
    return int(np.random.SeedSequence([seed, purpose]).generate_state(1, dtype=np.uint64)[0] >> 1)


def torch_generator(seed: int, purpose: int) -> torch.Generator:
    """A CPU ``torch.Generator`` seeded for ``(seed, purpose)``."""
    import torch

    return torch.Generator().manual_seed(derived_seed(seed, purpose))


def agent_streams(seeds: Sequence[int], purpose: int) -> list[torch.Generator]:
    """One generator per agent seed for ``purpose``."""
    return [torch_generator(s, purpose) for s in seeds]


def generator_states(groups: Sequence[Sequence[torch.Generator]]) -> list[list[Tensor]]:
    """The states of groups of generators (for a checkpoint)."""
    return [[g.get_state() for g in group] for group in groups]


def restore_generators(
    groups: Sequence[Sequence[torch.Generator]], states: Sequence[Sequence[Tensor]]
) -> None:
    """Set groups of generators to what :func:`generator_states` returned."""
    for group, saved in zip(groups, states, strict=True):
        for g, state in zip(group, saved, strict=True):
            g.set_state(state)
