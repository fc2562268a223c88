"""Per-agent random draws for acting: each agent's numbers come from its own generator, so an
agent acts the same alone or in a population."""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import Tensor


def uniform_actions(generators: Sequence[torch.Generator], count: int, act_dim: int) -> Tensor:
    """Uniform actions in [-1, 1], ``(K, count, act_dim)``: agent k's from ``generators[k]``
    (the random warm-up before learning starts)."""
    shape = (count, act_dim)
    return torch.stack([2.0 * torch.rand(shape, generator=g) - 1.0 for g in generators])


def standard_normal(generators: Sequence[torch.Generator], shape: Sequence[int]) -> Tensor:
    """N(0, 1) draws ``(K, *shape)``: agent k's from ``generators[k]``."""
    return torch.stack([torch.randn(tuple(shape), generator=g) for g in generators])
