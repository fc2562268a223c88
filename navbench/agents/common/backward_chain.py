"""A stacked MLP's backward pass through its hidden layers as one compiled call, with the
numbers of the layer-by-layer pass.

Below the last layer (its narrow forms stay :mod:`~navbench.agents.common.narrow_grads`'),
each hidden layer's backward is a weight gradient ``x^T d`` into the optimiser's buffer, a bias
gradient ``sum_batch d`` and, below the first, the input's gradient ``d W^T`` through ReLU's
backward. Where every one of those products runs on the compiled BLAS calls (the probes of
:mod:`~navbench.agents.common.openblas_products`) and the sums by
:mod:`~navbench.agents.common.column_sums`' loop (torch's order, checked), a
:class:`~navbench.agents.common.call_chain.Chain` makes the same calls from one compiled
function, prepared once per layout; elsewhere the layer-by-layer pass runs."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import torch
from torch import Tensor

from navbench.agents.common import call_chain, column_sums, openblas_products
from navbench.agents.common.call_chain import COLUMN_SUMS, Chain, packed, program_row, sgemm_row
from navbench.agents.common.openblas_calls import AS_IS, GATED


def grads_key(grads: Sequence[Tensor] | None, count: int) -> tuple[Any, ...] | None:
    """The first ``count`` gradient buffers' layouts (shapes, strides, addresses' offsets from
    64 bytes, dtypes, devices: a chain writes into them at the addresses it is given), or None
    for no buffers."""
    if grads is None:
        return None
    return tuple(
        (g.shape, g.stride(), g.data_ptr() % 64, g.dtype, g.is_cpu, g.requires_grad)
        for g in grads[:count]
    )


def make_chain(
    inputs: Sequence[Tensor],
    weights_t: Sequence[Tensor],
    d: Tensor,
    grads: Sequence[Tensor] | None,
    input_grad: bool,
) -> Chain | None:
    """The chain of the backward through layers ``len(inputs) - 1`` down to 0 (``inputs[l]``
    layer ``l``'s input, a ReLU's output above layer 0; ``weights_t[l]`` its weights
    transposed; ``d`` the gradient of the top one's output; ``grads`` the gradient buffers,
    ``[W0, b0, W1, b1, ...]``, or None). Run with the table ``(*inputs' addresses, d's, *the
    buffers')``, it returns each layer's input gradient from the top down (the last one layer
    0's only with ``input_grad``, and only where its product runs on those calls: elsewhere the
    caller makes it from the last one, with one fewer output). None where some other step would
    not run as one of its calls."""
    lib = call_chain.library()
    top = len(inputs) - 1
    if lib is None or not packed(d):
        return None
    members, batch = d.shape[0], d.shape[1]
    grad_at = top + 2  # the buffers' entries in the table, then the fresh outputs'
    fresh_at = grad_at + (0 if grads is None else 2 * (top + 1))
    rows, fresh = [], []
    current = top + 1  # d's entry
    for layer in range(top, -1, -1):
        x = inputs[layer]
        if grads is not None:
            steps = _gradient_rows(x, d, grads, layer, current, grad_at)
            if steps is None:
                return None
            rows += steps
        if layer == 0 and not input_grad:
            break
        gate = x if layer > 0 else None
        if gate is not None and not packed(gate):
            return None
        plan = openblas_products.plan_of(d, weights_t[layer])
        step = None if plan is None else sgemm_row(
            plan, members, GATED if gate is not None else AS_IS, A_AT=current,
            B_ADDRESS=weights_t[layer].data_ptr(), C_AT=fresh_at + len(fresh),
            GATE_AT=layer if gate is not None else -1,
        )  # fmt: skip
        if step is None and layer == 0 and rows:
            break  # the input's own gradient on torch: left to the caller (see above)
        if step is None:
            return None
        rows.append(step)
        current = fresh_at + len(fresh)
        fresh.append((members, batch, weights_t[layer].shape[2]))
        d = torch.empty(fresh[-1], dtype=torch.float32, device="cpu")  # the next d: packed
    return Chain.of(rows, fresh, lib)


def _gradient_rows(
    x: Tensor, d: Tensor, grads: Sequence[Tensor], layer: int, d_at: int, grad_at: int
) -> list[list[int]] | None:
    """The rows writing layer ``layer``'s weight gradient ``x^T d`` and bias gradient (``d``
    summed over the batch) into ``grads``, or None where either would not be a chain's call."""
    weight, bias = grads[2 * layer], grads[2 * layer + 1]
    members, batch, width = d.shape
    plan = openblas_products.plan_of(x.transpose(1, 2), d, None, weight)
    if plan is None or not column_sums.matches_torch(batch, width):
        return None
    if not (packed(bias) and bias.shape == (members, 1, width)):
        return None
    product = sgemm_row(plan, members, A_AT=layer, B_AT=d_at, C_AT=grad_at + 2 * layer)
    sums = program_row(COLUMN_SUMS, M=batch, N=width, MEMBERS=members, A_AT=d_at,
               C_AT=grad_at + 2 * layer + 1)  # fmt: skip
    return [product, sums]
