"""Stacked MLPs: the networks of K independent agents as one set of batched weights.

Member ``m`` of a :class:`StackedMLP` has its own weights ``W_l[m]`` and biases ``b_l[m]``;
the forward pass is one ``baddbmm`` per layer over all members, so K small networks cost about
as much as one on a CPU. Members never mix: ``out[m]`` depends on ``x[m]`` and member ``m``'s
weights only.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from itertools import pairwise

import torch
from torch import Tensor


class StackedMLP:
    """``members`` MLPs of layer widths ``sizes`` (input first), ReLU between layers, an
    optional ``tanh`` on the output. ``x`` is ``(members, batch, sizes[0])``.

    Args:
        members: number of independent networks.
        sizes: layer widths, e.g. ``(16, 128, 128, 2)``.
        generators: one ``torch.Generator`` per member, used (in member order, layer by layer)
            for PyTorch's default ``nn.Linear`` initialisation, U(-1/sqrt(fan_in), +1/sqrt(fan_in))
            for weights and biases.
        tanh: squash the output into (-1, 1).
    """

    def __init__(
        self,
        members: int,
        sizes: Sequence[int],
        generators: Sequence[torch.Generator],
        tanh: bool = False,
    ) -> None:
        if len(generators) != members:
            raise ValueError(f"generators: need one per member ({members}), got {len(generators)}")
        self.members = members
        self.sizes = tuple(int(s) for s in sizes)
        self.tanh = tanh
        self.weights = [torch.empty(members, i, o) for i, o in pairwise(sizes)]
        self.biases = [torch.empty(members, 1, o) for o in sizes[1:]]
        for m, generator in enumerate(generators):
            for w, b in zip(self.weights, self.biases, strict=True):
                bound = 1.0 / math.sqrt(w.shape[1])
                w[m].uniform_(-bound, bound, generator=generator)
                b[m].uniform_(-bound, bound, generator=generator)
        for p in self.parameters():
            p.requires_grad_(True)

    def parameters(self) -> list[Tensor]:
        """Weights and biases, layer by layer: ``[W0, b0, W1, b1, ...]``."""
        return [p for pair in zip(self.weights, self.biases, strict=True) for p in pair]

    def __call__(self, x: Tensor, first: int | None = None) -> Tensor:
        """Outputs ``(members, batch, sizes[-1])``; with ``first``, only members
        ``0 .. first - 1`` are evaluated (``x`` then holds ``first`` members)."""
        last = len(self.weights) - 1
        for layer, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
            if first is not None:
                w, b = w[:first], b[:first]
            x = torch.baddbmm(b, x, w)
            if layer < last:
                x = torch.relu(x)
        return torch.tanh(x) if self.tanh else x

    def clone(self) -> StackedMLP:
        """An independent copy (e.g. a target network), without gradients."""
        copy = object.__new__(StackedMLP)
        copy.members, copy.sizes, copy.tanh = self.members, self.sizes, self.tanh
        copy.weights = [w.detach().clone() for w in self.weights]
        copy.biases = [b.detach().clone() for b in self.biases]
        return copy

    def member(self, m: int) -> list[Tensor]:
        """Member ``m``'s parameters (copies), ``[W0, b0, ...]`` with the member axis dropped."""
        return [p[m].detach().clone() for p in self.parameters()]


def critic_input(obs: Tensor, action: Tensor, copies: int) -> Tensor:
    """``(K, B, obs+act)`` repeated for ``copies`` critics per agent: ``(copies * K, B, obs+act)``,
    critic ``j`` of agent ``k`` at index ``j * K + k``."""
    x = torch.cat([obs, action], dim=-1)
    return x.repeat(copies, 1, 1) if copies > 1 else x


def critic_values(critic: StackedMLP, obs: Tensor, action: Tensor, copies: int) -> Tensor:
    """Q-values ``(copies, K, B)`` of a stack of ``copies`` critics per agent (critic ``j`` of
    agent ``k`` is member ``j * K + k``) for ``(K, B, ...)`` observations and actions."""
    q = critic(critic_input(obs, action, copies))
    return q.view(copies, obs.shape[0], -1)


@torch.no_grad()
def soft_update(target: StackedMLP, online: StackedMLP, tau: Tensor) -> None:
    """``target <- (1 - tau) * target + tau * online`` with ``tau`` per member ``(members,)``
    (one fused lerp when every member has the same rate)."""
    targets, params = target.parameters(), online.parameters()
    if bool((tau == tau[0]).all()):
        torch._foreach_lerp_(targets, params, float(tau[0]))
        return
    step = torch._foreach_sub(params, targets)
    torch._foreach_mul_(step, [tau.view(-1, *([1] * (p.dim() - 1))) for p in params])
    torch._foreach_add_(targets, step)
