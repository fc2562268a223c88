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
        """Apply one Adam step with ``grads`` (matching ``params``), as multi-tensor ops."""
        beta1, beta2 = self.betas
        self.step_count += 1
        bias1 = 1.0 - beta1**self.step_count
        bias2_sqrt = math.sqrt(1.0 - beta2**self.step_count)
        grads = list(grads)
        torch._foreach_lerp_(self.exp_avg, grads, 1.0 - beta1)
        torch._foreach_mul_(self.exp_avg_sq, beta2)
        torch._foreach_addcmul_(self.exp_avg_sq, grads, grads, value=1.0 - beta2)
        denom = torch._foreach_sqrt(self.exp_avg_sq)
        torch._foreach_div_(denom, bias2_sqrt)
        torch._foreach_add_(denom, self.eps)
        ratio = torch._foreach_div(self.exp_avg, denom)
        torch._foreach_mul_(ratio, self._lr_views)
        torch._foreach_add_(self.params, ratio, alpha=-1.0 / bias1)

    @property
    def _lr_views(self) -> list[Tensor]:
        """The per-member learning rate shaped to broadcast against each parameter."""
        if getattr(self, "_views_of", None) is not self.lr:
            self._views = [self.lr.view(-1, *([1] * (p.dim() - 1))) for p in self.params]
            self._views_of = self.lr
        return self._views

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
