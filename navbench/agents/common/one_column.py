"""A layer with one or two output columns (a critic's value, an actor's two actions), the same
sums for every stack size.

torch's CPU product ``b + x w`` for a stack ``(S, B, n) x (S, n, 1)`` takes one of three paths.
Below 400 multiply-adds per member (``B * n``), for any stack size, it is torch's own loop:
``x_0 w_0 + x_1 w_1 + ...`` in input order from zero, each product and sum rounded to float32,
then ``+ b``. At or above it, for a stack of two or more members, it is a loop that starts from
``b`` and sums in input order; for a stack of one, MKL's matrix-vector kernel, which sums in
another order. On an AMD EPYC (Zen 2) the last two disagreed in the last bits, so a lone DDPG
agent (one critic: a stack of one) drifted from the same agent inside a population by about
1e-9 per update.

:func:`column_product` runs the loops of the first two paths, compiled, for every stack size:
four rows at a time, each row's sum still in input order, so a member's numbers never depend
on the stack around it. It is 2.6x torch's loop for a TD3 agent's twin critics at batch 128 and
3.1x for eight agents' at batch 32; for a stack of one it costs 4-5 us more than MKL's kernel
(measured on an AMD EPYC, Zen 2). Whether this machine's torch sums stacks that way is checked
once per process on a probe (:func:`matches_torch`); where it does not, torch's product is
kept, and so is the drift.

Two columns take torch's same loops, column by column (on an AMD EPYC Zen 5 torch's stacked
``baddbmm`` gave those sums for one to eight members at batches 1 to 128): the loop is 2.1-2.4x
torch's for an actor's last layer there (5.7 against 12.1 us for one agent at batch 128), and is
checked on its own probe (:func:`matches_torch` of width 2).
"""

from __future__ import annotations

from functools import cache
from typing import Any

import numpy as np
import torch
from torch import Tensor

from navbench.agents.common.openblas_products import product
from navbench.compiled import AVAILABLE, _jit


@_jit
def _one_column(x, w, b, out, bias_first):  # type: ignore[no-untyped-def]
    """``out[s, i, j] = b[s, 0, j] + sum_k x[s, i, k] * w[s, k, j]`` for each of ``w``'s
    columns ``j``, summed in ``k`` order, every product and partial sum rounded to float32,
    starting from the bias if ``bias_first``, else from zero with the bias added last; four
    rows share a pass over a column of ``w``."""
    members, rows, inputs = x.shape
    zero = np.float32(0.0)
    for s in range(members):
        for j in range(w.shape[2]):
            bias = b[s, 0, j]
            start = bias if bias_first else zero
            i = 0
            while i + 4 <= rows:
                a0 = a1 = a2 = a3 = start
                for k in range(inputs):
                    wk = w[s, k, j]
                    a0 = a0 + x[s, i, k] * wk
                    a1 = a1 + x[s, i + 1, k] * wk
                    a2 = a2 + x[s, i + 2, k] * wk
                    a3 = a3 + x[s, i + 3, k] * wk
                if not bias_first:
                    a0, a1, a2, a3 = bias + a0, bias + a1, bias + a2, bias + a3
                out[s, i, j], out[s, i + 1, j], out[s, i + 2, j], out[s, i + 3, j] = a0, a1, a2, a3
                i += 4
            while i < rows:
                a0 = start
                for k in range(inputs):
                    a0 = a0 + x[s, i, k] * w[s, k, j]
                out[s, i, j] = a0 if bias_first else bias + a0
                i += 1


#: The widest output :func:`column_product` computes.
COLUMNS = 2
#: torch's CPU product runs its own loop below this many multiply-adds per member (rows x
#: inputs x columns), summing from zero and adding the bias last; at or above it, a loop from
#: the bias (MKL's kernel for a one-column stack of one).
TORCH_LOOP_BELOW = 400


def column_product(x: Tensor, w: np.ndarray, b: np.ndarray) -> Tensor:
    """``b + x w`` ``(S, B, c)`` by the compiled loop, for ``x`` ``(S, B, n)`` (float32, on
    the CPU, no gradient wanted) and the weights ``w`` ``(S, n, c)`` and biases ``b``
    ``(S, 1, c)`` as numpy views (kept by the caller: converting costs more than the sums)."""
    out = np.empty((x.shape[0], x.shape[1], w.shape[2]), dtype=np.float32)
    multiply_adds = x.shape[1] * x.shape[2] * w.shape[2]  # per member
    inputs = x.detach().numpy() if x.requires_grad else x.numpy()  # detach: a new tensor
    _one_column(inputs, w, b, out, multiply_adds >= TORCH_LOOP_BELOW)
    return torch.from_numpy(out)


def column_usable(b: Tensor, x: Tensor, w: Tensor) -> bool:
    """Whether :func:`column_product` computes ``b + x w``: weights ``(S, n, c)`` with ``c``
    up to :data:`COLUMNS` and biases ``(S, 1, c)`` with ``x``, float32 on the CPU, on a machine
    whose torch sums stacks of that width the same way."""
    width = w.shape[-1]
    return (
        width <= COLUMNS
        and tuple(b.shape) == (w.shape[0], 1, width)
        and w.dtype == x.dtype == b.dtype == torch.float32
        and w.is_cpu
        and x.is_cpu
        and matches_torch(width)
    )


class _OneColumn(torch.autograd.Function):
    """:func:`column_product` with the gradients autograd gives ``torch.baddbmm``."""

    @staticmethod
    def forward(ctx: Any, b: Tensor, x: Tensor, w: Tensor) -> Tensor:
        ctx.save_for_backward(x, w)
        return column_product(x, w.detach().numpy(), b.detach().numpy())

    @staticmethod
    def backward(ctx: Any, grad: Tensor) -> tuple[Tensor, Tensor, Tensor]:
        x, w = ctx.saved_tensors
        grad_b = grad.sum(1, keepdim=True)
        return grad_b, torch.bmm(grad, w.transpose(1, 2)), torch.bmm(x.transpose(1, 2), grad)


def affine(
    b: Tensor, x: Tensor, w: Tensor, arrays: tuple[np.ndarray, np.ndarray] | None = None
) -> Tensor:
    """``torch.baddbmm(b, x, w)``, through :func:`column_product` where it is
    :func:`column_usable` (and differentiable there, as ``baddbmm`` is), else through
    :func:`~navbench.agents.common.openblas_products.product` (OpenBLAS where its probe finds
    torch's numbers, torch's product elsewhere and where autograd records); ``arrays``: ``w`` and
    ``b`` as numpy views, if the caller keeps them (converting costs more than the sums)."""
    if not column_usable(b, x, w):
        return product(x, w, b)
    if torch.is_grad_enabled() and (b.requires_grad or x.requires_grad or w.requires_grad):
        return _OneColumn.apply(b, x, w)
    w_np, b_np = arrays if arrays is not None else (w.detach().numpy(), b.detach().numpy())
    return column_product(x, w_np, b_np)


@cache
def matches_torch(width: int = 1) -> bool:
    """Whether the compiled loop gives this machine's stacked ``torch.baddbmm`` bit for bit
    for ``width`` output columns (stacks of 2 to 16, batches of 4 to 128, 16 to 512 inputs;
    once per process and width)."""
    if not AVAILABLE or not 1 <= width <= COLUMNS:
        return False
    generator = torch.Generator().manual_seed(width - 1)
    probes = [(2, 32, 128), (16, 32, 128), (2, 128, 128), (3, 7, 18), (2, 4, 100), (2, 32, 33)]
    probes += [(2, 16, 127), (3, 64, 512)]
    probes += [(2, 12, 16), (2, 13, 16), (2, 25, 16)] if width > 1 else []  # about the threshold
    for members, rows, inputs in probes:
        x = torch.randn(members, rows, inputs, generator=generator)
        w = torch.randn(members, inputs, width, generator=generator) / np.sqrt(inputs)
        b = torch.randn(members, 1, width, generator=generator)
        if not torch.equal(column_product(x, w.numpy(), b.numpy()), torch.baddbmm(b, x, w)):
            return False
    return True
