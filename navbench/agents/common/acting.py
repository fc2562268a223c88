"""Per-agent random draws for acting: each agent's numbers come from its own generator, so an
agent acts the same alone or in a population."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import torch
from torch import Tensor


def uniform_actions(
    generators: Sequence[torch.Generator], count: int, act_dim: int, device: Any = None
) -> Tensor:
    """Uniform actions in [-1, 1], ``(K, count, act_dim)`` on ``device`` (default CPU): agent
    k's from ``generators[k]`` (the random warm-up before learning starts)."""
    shape = (count, act_dim)
    draws = stacked([2.0 * torch.rand(shape, generator=g) - 1.0 for g in generators])
    return draws if device is None else draws.to(device)


def standard_normal(
    generators: Sequence[torch.Generator], shape: Sequence[int], device: Any = None
) -> Tensor:
    """N(0, 1) draws ``(K, *shape)`` on ``device`` (default CPU): agent k's from
    ``generators[k]`` (CPU generators, so every device draws the same numbers)."""
    draws = torch.empty((len(generators), *shape))
    if len(generators) == 1:  # the lone row is the whole tensor: its numbers, 3 us sooner
        draws.normal_(generator=generators[0])
    else:
        for row, generator in zip(draws, generators, strict=True):  # randn's numbers, unstacked
            row.normal_(generator=generator)
    return draws if device is None else draws.to(device)


def random_indices(generators: Sequence[torch.Generator], high: int, count: int) -> Tensor:
    """Integers uniform in ``[0, high)``, ``(K, count)`` int64 on the CPU: agent k's from
    ``generators[k]`` (``torch.randint``'s numbers)."""
    draws = torch.empty((len(generators), count), dtype=torch.int64)
    if len(generators) == 1:  # as in standard_normal
        draws.random_(0, high, generator=generators[0])
    else:
        for row, generator in zip(draws, generators, strict=True):
            row.random_(0, high, generator=generator)
    return draws


def stacked(tensors: Sequence[Tensor]) -> Tensor:
    """``torch.stack(tensors)``; a lone agent's tensor gains its axis as a view (no copy)."""
    return tensors[0].unsqueeze(0) if len(tensors) == 1 else torch.stack(list(tensors))
