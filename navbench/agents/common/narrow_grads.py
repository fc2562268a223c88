"""The backward's products with a narrow last factor (a critic's value, an actor's actions),
in faster forms with the same sums.

torch's CPU batched product with one or two output columns is a slow loop: a weight gradient
``x^T d`` for a ``(2, 128, 128) x (2, 128, 1)`` stack took 47 us on an AMD EPYC (Zen 2). The same
gradient as ``(d^T x)^T`` took 9 us and summed in the same order, and a one-column input
gradient ``d w^T`` is a one-term sum, which is the broadcast product rounded once. Whether the
narrow forms equal this machine's ``bmm`` bit for bit depends on the input width (on that EPYC
they did for widths 1 to 5 and every multiple of 4, not for 18, 33 or 127), so it is checked on
a probe once per process and input width (:func:`narrow_forms_exact`); elsewhere, and off the
CPU, ``bmm``'s product is kept (:func:`~navbench.agents.common.openblas_products.product`: on
OpenBLAS where that gives the same numbers). Either way the numbers are autograd's.
"""

from __future__ import annotations

from functools import cache

import torch
from torch import Tensor

from navbench.agents.common.openblas_products import product, relu_backward_

#: Output widths up to this take the transposed weight gradient.
NARROW = 2


def weight_grad(x: Tensor, d: Tensor, out: Tensor) -> None:
    """Write ``x^T d`` (a layer's weight gradient, ``(members, in, out)``, for its input ``x``
    and output gradient ``d``) into ``out``: as ``(d^T x)^T`` where that is exact here."""
    if d.shape[-1] <= NARROW and d.is_cpu and narrow_forms_exact(x.shape[-1]):
        _transposed_weight_grad(x, d, out)
    else:
        product(x.transpose(1, 2), d, out=out)


def input_grad_of(d: Tensor, w_t: Tensor, gate: Tensor | None = None) -> Tensor:
    """``d w^T`` (the gradient of a layer's input) for ``w_t``, the weights transposed: the
    broadcast product for one output column where that is exact here. With ``gate`` (the
    input, a ReLU's output), through ReLU's backward too: zero where ``gate <= 0``, torch's
    ``threshold_backward``."""
    if d.shape[-1] == 1 and d.is_cpu and narrow_forms_exact(w_t.shape[-1]):
        grad = d * w_t
        return grad if gate is None else relu_backward_(grad, gate)
    return product(d, w_t, gate=gate)


def _transposed_weight_grad(x: Tensor, d: Tensor, out: Tensor) -> None:
    if d.shape[-1] == 1:  # (members, in, 1) and (members, 1, in) share one memory layout
        torch.bmm(d.transpose(1, 2), x, out=out.view(out.shape[0], 1, -1))
    else:
        out.copy_(torch.bmm(d.transpose(1, 2), x).transpose(1, 2))


@cache
def narrow_forms_exact(inputs: int) -> bool:
    """Whether the narrow forms give this machine's ``bmm`` bit for bit for layers of
    ``inputs`` inputs, and a lone member its row of a stack (a probe of stacks of 1 to 16,
    batches of 7 to 256 and widths 1 and 2; once per process and width)."""
    generator = torch.Generator().manual_seed(inputs)
    for members in (1, 2, 16):
        for batch in (7, 32, 100, 256):
            for width in range(1, NARROW + 1):
                x = torch.randn(members, batch, inputs, generator=generator)
                d = torch.randn(members, batch, width, generator=generator)
                got = torch.empty(members, inputs, width)
                _transposed_weight_grad(x, d, got)
                if not torch.equal(got, torch.bmm(x.transpose(1, 2), d)):
                    return False
                lone = torch.empty(1, inputs, width)
                _transposed_weight_grad(x[-1:], d[-1:], lone)
                if not torch.equal(lone, got[-1:]):
                    return False
                if width == 1:
                    w_t = torch.randn(members, 1, inputs, generator=generator)
                    if not torch.equal(d * w_t, torch.bmm(d, w_t)):
                        return False
    return True
