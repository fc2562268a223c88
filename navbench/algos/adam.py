"""Adam over stacked parameters with a learning rate per member.

The arithmetic is ``torch.optim.Adam``'s (single-tensor path, default betas and eps), written so
that the learning rate may differ along the member axis; it is elementwise, so members are
updated independently of each other.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import torch
from torch import Tensor


class StackedAdam:
    """Adam for ``params`` whose first axis is the member axis.

    Args:
        params: the tensors to optimise (each ``(members, ...)``).
        lr: learning rate per member, shape ``(members,)``.
        betas, eps: as in ``torch.optim.Adam``.
    """

    def __init__(
        self,
        params: Sequence[Tensor],
        lr: Tensor,
        betas: tuple[float, float] = (0.9, 0.999),
        eps: float = 1e-8,
    ) -> None:
        self.params = list(params)
        self.lr = lr.detach().clone().to(torch.float32)
        self.betas = betas
        self.eps = eps
        self.step_count = 0
        self.exp_avg = [torch.zeros_like(p) for p in self.params]
        self.exp_avg_sq = [torch.zeros_like(p) for p in self.params]

    @torch.no_grad()
    def step(self, grads: Sequence[Tensor]) -> None:
        """Apply one Adam step with ``grads`` (matching ``params``)."""
        beta1, beta2 = self.betas
        self.step_count += 1
        bias1 = 1.0 - beta1**self.step_count
        bias2_sqrt = math.sqrt(1.0 - beta2**self.step_count)
        for p, g, m, v in zip(self.params, grads, self.exp_avg, self.exp_avg_sq, strict=True):
            m.lerp_(g, 1.0 - beta1)
            v.mul_(beta2).addcmul_(g, g, value=1.0 - beta2)
            denom = (v.sqrt() / bias2_sqrt).add_(self.eps)
            step_size = (self.lr / bias1).view(-1, *([1] * (p.dim() - 1)))
            p.sub_(step_size * (m / denom))

    def state_dict(self) -> dict[str, object]:
        """Moments, step count and learning rates (tensors and ints only)."""
        return {
            "step_count": self.step_count,
            "lr": self.lr.clone(),
            "exp_avg": [m.clone() for m in self.exp_avg],
            "exp_avg_sq": [v.clone() for v in self.exp_avg_sq],
        }

    def load_state_dict(self, state: dict[str, object]) -> None:
        """Restore what :meth:`state_dict` returned."""
        self.step_count = int(state["step_count"])  # type: ignore[call-overload]
        self.lr = state["lr"].clone()  # type: ignore[attr-defined]
        for dst, src in zip(self.exp_avg, state["exp_avg"], strict=True):  # type: ignore[call-overload]
            dst.copy_(src)
        for dst, src in zip(self.exp_avg_sq, state["exp_avg_sq"], strict=True):  # type: ignore[call-overload]
            dst.copy_(src)
