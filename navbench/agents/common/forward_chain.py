"""A stacked MLP's forward pass as one compiled call, with the numbers of its layer-by-layer
pass.

Where every hidden layer of a pass runs on the compiled BLAS calls
(:mod:`~navbench.agents.common.openblas_products`, its probes passed) with its ReLU in the same
call, and the last layer either does too or is one or two columns wide
(:mod:`~navbench.agents.common.one_column`), the pass's calls -- the same
``cblas_sgemm_batch_strided`` arguments for each member, the same compiled loops -- are made
from one compiled function (:class:`~navbench.agents.common.call_chain.Chain`, which on more
threads spreads all of them by members), prepared once per input layout. The numbers cannot
differ; what goes is the Python between the layers: a critic's pass at batch 32 took 16 us in
place of 22 (two critics, one thread, AMD EPYC Zen 5). Anything else (a product on torch,
gradients recorded, the floor recording its products) keeps the layer-by-layer pass."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import torch
from torch import Tensor

from navbench.agents.common import call_chain, one_column, openblas_products
from navbench.agents.common.call_chain import COLUMN, Chain, program_row, sgemm_row
from navbench.agents.common.openblas_calls import AS_IS, RELU


def chain_key(x: Tensor, first: int | None) -> tuple[Any, ...] | None:
    """The key of ``x``'s layout among a stack's chains (shape, strides, address's offset from
    64 bytes, members, torch's threads), or None where no chain can run it (not a float32 CPU
    tensor, or a gradient wanted)."""
    if not (x.is_cpu and x.dtype is torch.float32) or x.requires_grad:
        return None
    return x.shape, x.stride(), x.data_ptr() % 64, first, torch.get_num_threads()


def make_chain(
    weights: Sequence[Tensor], biases: Sequence[Tensor], x: Tensor, hidden_relu: bool = True
) -> Chain | None:
    """The chain of the layers ``biases[l] + x W[l]`` (``weights`` ``(S, in, out)``, ReLU
    after all but the last when ``hidden_relu``) for inputs laid out as ``x`` ``(S, B, in)``:
    run with the table ``(x's address,)``, it returns each layer's output. None where some
    layer would not run as one of the chain's calls: its product on torch (its layout's probe
    failed), or no chains here (:func:`~navbench.agents.common.
    call_chain.library`)."""
    lib = call_chain.library()
    if lib is None:
        return None
    members, batch = x.shape[0], x.shape[1]
    rows, shapes = [], []
    a = x
    for layer, (w, b) in enumerate(zip(weights, biases, strict=True)):
        w, b = w.detach(), b.detach()
        last = layer == len(weights) - 1
        operands = {"A_AT": layer, "B_ADDRESS": w.data_ptr(), "BIAS_ADDRESS": b.data_ptr(),
                    "C_AT": layer + 1}  # fmt: skip
        if last and one_column.column_usable(b, a, w):  # the pass's own one_column loop
            step = _column_row(a, w, b, operands)
        else:  # its product (a last layer's too: see one_column.affine)
            plan = openblas_products.plan_of(a, w, b)
            after = RELU if hidden_relu and not last else AS_IS
            step = None if plan is None else sgemm_row(plan, members, after, **operands)
        if step is None:
            return None
        rows.append(step)
        shapes.append((members, batch, w.shape[2]))
        a = torch.empty(shapes[-1], dtype=torch.float32, device="cpu")  # the next input: packed
    return Chain.of(rows, shapes, lib)


def _column_row(a: Tensor, w: Tensor, b: Tensor, operands: dict[str, int]) -> list[int] | None:
    """The row of a one- or two-column last layer by :mod:`~navbench.agents.common.one_column`'s
    loop, or None where its operands are not packed (the chain's loop indexes them so)."""
    if not (a.is_contiguous() and w.is_contiguous() and b.is_contiguous()):
        return None
    members, batch, inputs = a.shape
    width = w.shape[2]
    bias_first = int(batch * inputs * width >= one_column.TORCH_LOOP_BELOW)
    return program_row(
        COLUMN, M=batch, N=width, K=inputs, MEMBERS=members, AFTER=bias_first, **operands
    )
