"""Adam over stacked parameters with a learning rate per member.

The arithmetic is ``torch.optim.Adam``'s (single-tensor path, default betas and eps), written so
that the learning rate may differ along the member axis; it is elementwise, so members are
updated independently of each other.

The moments live in flat buffers and a step is three whole-buffer passes on a CPU (the compiled
loops of :mod:`~navbench.agents.common.adam_kernels` around torch's square root, with torch's
operations' numbers; one pass where :mod:`~navbench.agents.common.adam_one_pass` reproduces that
square root: MKL's SSE kernel, or the correctly rounded one) or a dozen in-place torch
operations elsewhere (nothing is allocated when the gradients are written into :attr:`grads`).
Parameters that are adjacent views of one tensor -- every
:class:`~navbench.agents.common.networks.StackedMLP` -- are updated in that tensor directly;
any other list of tensors is gathered into a buffer and written back.

Every :data:`FLUSH_EVERY` steps, moments smaller than the smallest normal float32 are set to
zero. A weight whose gradient stays zero (a ReLU that never fires) has moments that decay
geometrically through the subnormal floats, and x86 CPUs take ~100 cycles per operation on
those: left alone they halved the speed of a K = 8 population within a few thousand steps. Such
a moment contributes under 1e-30 to a step, far below a float32 weight's resolution; this is
the one place where the numbers differ from ``torch.optim.Adam``'s.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import torch
from torch import Tensor

from navbench.agents.common import adam_kernels, adam_one_pass
from navbench.agents.common.adam_kernels import Buffer, matches_torch
from navbench.agents.common.grad_mode import without_grad


def flat_view(tensors: Sequence[Tensor]) -> Tensor | None:
    """The 1-D tensor whose consecutive pieces are exactly ``tensors`` (contiguous and adjacent
    in one storage, in order), or None if they are not laid out that way."""
    if not tensors or not all(t.is_contiguous() for t in tensors):
        return None
    first = tensors[0]
    storage = first.untyped_storage().data_ptr()
    offset = first.storage_offset()
    for t in tensors:
        if t.untyped_storage().data_ptr() != storage or t.storage_offset() != offset:
            return None
        offset += t.numel()
    base = first.detach()
    return base.as_strided((offset - first.storage_offset(),), (1,), first.storage_offset())


#: The steps' torch operations (other devices, or where the compiled passes differ from them).
_TORCH_PASSES = (adam_kernels.torch_moments, adam_kernels.torch_apply)
_FUSED_PASSES = (adam_kernels.moments, adam_kernels.apply)
#: Steps between two flushes of subnormal moments to zero.
FLUSH_EVERY = 16
#: The smallest normal float32: Adam's zero second moments are raised to it before the sqrt.
_TINY = adam_kernels.TINY


def zero_safe(eps: float, beta2: float) -> bool:
    """Whether raising second moments below :data:`_TINY` to it leaves every Adam step
    unchanged: ``sqrt(v) / sqrt(1 - beta2**t) + eps`` rounds to ``eps`` either way when
    ``sqrt(_TINY) / sqrt(1 - beta2)`` is under a quarter ulp of ``eps`` (true for the default
    eps 1e-8)."""
    return math.sqrt(_TINY) / math.sqrt(1.0 - beta2) < eps * 2.0**-26


def spread_over(values: Tensor, tensors: Sequence[Tensor]) -> Tensor:
    """``values`` ``(members,)`` spread over the concatenated ``tensors`` (each
    ``(members, ...)``): every float gets its member's value (float32, flat, on the tensors'
    device)."""
    values = values.to(torch.float32)
    parts = [values.view(-1, *([1] * (t.dim() - 1))).expand(t.shape) for t in tensors]
    return torch.cat([part.reshape(-1) for part in parts]).to(tensors[0].device)


class StackedAdam:
    """Adam for ``params`` whose first axis is the member axis.

    Args:
        params: the tensors to optimise (each ``(members, ...)``).
        lr: learning rate per member, shape ``(members,)`` (a CPU tensor; kept there).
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
        self.betas = betas
        self.eps = eps
        self.step_count = 0
        self._flat_params = flat_view(self.params)
        sizes = [p.numel() for p in self.params]
        total = sum(sizes)
        like = self.params[0]
        self._sizes = sizes
        self._exp_avg = torch.zeros(total, dtype=like.dtype, device=like.device)
        self._exp_avg_sq = torch.zeros_like(self._exp_avg)
        self._grad = torch.empty_like(self._exp_avg)
        self._scratch = torch.empty_like(self._exp_avg)
        self._ratio = torch.empty_like(self._exp_avg)
        # torch's CPU sqrt is ~10x slower on exact zeros, which ReLUs that never fire leave in
        # the second moment; raising them to _TINY first costs one cheap pass and no change
        self._raise_zeros = zero_safe(eps, betas[1])
        self._grad_views = self._split(self._grad)
        self._choose_passes()
        self.lr = lr.detach().clone().to(torch.float32)

    def _choose_passes(self) -> None:
        """Decide, on this machine, whether a step runs as adam_kernels' compiled passes
        (``_fused``: same numbers, fewer passes; torch's lerp_ rounds as the compiled loop
        does for weights 1 - beta1 under 0.5) and whether those run as one pass
        (``_one_pass``: :mod:`~navbench.agents.common.adam_one_pass`, with the square roots
        of ``_root_kind``, the kind that gives torch's here)."""
        like = self._exp_avg
        self._fused = (
            like.device.type == "cpu"
            and like.dtype == torch.float32
            and self.betas[0] > 0.5
            and matches_torch()
        )
        self._root_kind = adam_one_pass.root_kind() if self._fused else None
        self._one_pass = self._root_kind is not None

    @property
    def lr(self) -> Tensor:
        """Learning rate per member ``(members,)``."""
        return self._lr

    @lr.setter
    def lr(self, value: Tensor) -> None:
        self._lr = value.detach().to("cpu", torch.float32)
        self._lr_flat = spread_over(self._lr, self.params)
        self._passes_args = self._buffers()

    def __getstate__(self) -> dict[str, object]:
        """The state for ``copy`` and ``pickle``: without the numpy views, which would become
        arrays of their own (:meth:`__setstate__` makes them again, of the copy's tensors)."""
        state = self.__dict__.copy()
        del state["_passes_args"]
        return state

    def __setstate__(self, state: dict[str, object]) -> None:
        """Restore a copy or a pickle (of this version or an older one, with or without the
        one-pass flag), the passes chosen again here: a pickle from another machine says
        nothing about this one."""
        self.__dict__.update(state)
        self._choose_passes()
        self._passes_args = self._buffers()

    def _buffers(self) -> tuple[Buffer, ...]:
        """``(grad, m, v, denom, lr, out)`` for the passes: numpy views for the compiled ones
        (made once here), the tensors for torch's (``out``: the flat parameters, or the ratio
        where the parameters are not one tensor)."""
        out = self._ratio if self._flat_params is None else self._flat_params
        buffers = (self._grad, self._exp_avg, self._exp_avg_sq, self._scratch, self._lr_flat, out)
        return tuple(t.detach().numpy() for t in buffers) if self._fused else buffers

    @property
    def grads(self) -> list[Tensor]:
        """The gradient buffer, one view per parameter: write gradients here and call
        :meth:`step` without arguments to skip a copy."""
        return self._grad_views

    @property
    def exp_avg(self) -> list[Tensor]:
        """First moments, one view per parameter."""
        return self._split(self._exp_avg)

    @property
    def exp_avg_sq(self) -> list[Tensor]:
        """Second moments, one view per parameter."""
        return self._split(self._exp_avg_sq)

    def _split(self, flat: Tensor) -> list[Tensor]:
        return [
            piece.view(p.shape)
            for piece, p in zip(flat.split(self._sizes), self.params, strict=True)
        ]

    @without_grad
    def step(self, grads: Sequence[Tensor] | None = None) -> None:
        """Apply one Adam step with ``grads`` (matching ``params``; None: the gradients already
        written into :attr:`grads`)."""
        beta1, beta2 = self.betas
        self.step_count += 1
        bias1 = 1.0 - beta1**self.step_count
        bias2_sqrt = math.sqrt(1.0 - beta2**self.step_count)
        if grads is not None:
            torch.cat([g.reshape(-1) for g in grads], out=self._grad)
        flush = self.step_count % FLUSH_EVERY == 0
        flat, alpha = self._flat_params, -1.0 / bias1
        if self._one_pass:
            adam_one_pass.step(
                self._passes_args, self.betas, self.eps, bias2_sqrt, alpha, flush=flush,
                raise_zeros=self._raise_zeros, accumulate=flat is not None, kind=self._root_kind,
            )  # fmt: skip
        else:
            grad, m, v, denom, lr, out = self._passes_args
            moments, apply = _FUSED_PASSES if self._fused else _TORCH_PASSES
            moments(grad, m, v, denom, self.betas, _TINY, flush, self._raise_zeros)
            self._scratch.sqrt_()
            apply(denom, m, lr, out, bias2_sqrt, self.eps, alpha, flat is not None)
        if flat is None:
            for p, piece in zip(self.params, self._split(self._ratio), strict=True):
                p.add_(piece, alpha=alpha)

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
