"""A stacked MLP's forward pass as one compiled call, with the numbers of its layer-by-layer
pass.

Where every hidden layer of a pass runs on OpenBLAS
(:mod:`~navbench.agents.common.openblas_products`, its probes passed, its members on one
thread) with its ReLU in the same call, and the last layer either does too or is one or two
columns wide (:mod:`~navbench.agents.common.one_column`), a :class:`ForwardChain` makes those
same calls -- the same ``cblas_sgemm_batch_strided`` arguments, the same compiled loops -- from
one compiled function, for one input layout, prepared once. The numbers cannot differ; what goes
is the Python between the layers: a critic's pass at batch 32 took 16 us in place of 22 (two
critics, one thread, AMD EPYC Zen 5). Anything else (a product on torch, members spread over
threads, gradients recorded, the floor recording its products) keeps the layer-by-layer pass.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from torch import Tensor

from navbench.agents.common import one_column, openblas_products
from navbench.agents.common.openblas_calls import AS_IS, RELU, Library
from navbench.compiled import AVAILABLE, _jit, floats_at

try:
    from numba import carray
except ImportError:  # pragma: no cover - numba is a dependency; the layer-by-layer pass runs
    carray = None

#: A program row: what a layer runs (:data:`SGEMM` or :data:`COLUMN`), then the call's numbers.
SGEMM, COLUMN = 0, 1
#: Program columns: the OpenBLAS call's (see :func:`~navbench.agents.common.openblas_calls.
#: stacked_sgemm`), or for :data:`COLUMN` rows, inputs and width (``M``, ``N``, ``K``), the
#: weights and biases at ``B`` and ``BIAS``, and whether the sums start from the bias
#: (``AFTER``).
_KIND, _TA, _TB, _M, _N, _K, _LDA, _SA, _B, _LDB, _SB, _BIAS, _SBIAS, _MEMBERS, _AFTER = range(15)


def _run_chain(address, getter, setter, program, x, outputs):  # type: ignore[no-untyped-def]
    """Each layer of ``program`` in turn, from the input at ``x`` into the packed outputs at
    ``outputs`` (a tuple of addresses, one per layer), each layer's input the last one's
    output."""
    a = x
    for layer in range(program.shape[0]):
        row, c = program[layer], outputs[layer]
        if row[_KIND] == SGEMM:
            _stacked(
                address, getter, setter, row[_TA], row[_TB], row[_M], row[_N], row[_K], a,
                row[_LDA], row[_SA], row[_B], row[_LDB], row[_SB], row[_BIAS], row[_SBIAS], c,
                row[_MEMBERS], row[_AFTER], 0, 1,
            )  # fmt: skip
        else:
            members, rows, width, inputs = row[_MEMBERS], row[_M], row[_N], row[_K]
            _one_column(
                carray(floats_at(a), (members, rows, inputs)),
                carray(floats_at(row[_B]), (members, inputs, width)),
                carray(floats_at(row[_BIAS]), (members, 1, width)),
                carray(floats_at(c), (members, rows, width)),
                row[_AFTER] != 0,
            )
        a = c


_RUN: Any = None
if AVAILABLE and carray is not None:
    from navbench.agents.common.one_column import _one_column
    from navbench.agents.common.openblas_calls import _CALLS

    _stacked = _CALLS[0]
    _RUN = _jit(_run_chain)


@dataclass(frozen=True)
class ForwardChain:
    """One input layout's forward pass of a stack: the compiled call's program (rows of
    int64, weights' addresses included: valid while the stack's storage is) and each layer's
    output shape."""

    program: np.ndarray
    shapes: tuple[tuple[int, int, int], ...]
    lib: Library

    def run(self, x: Tensor) -> list[Tensor]:
        """Each layer's output (fresh tensors, the last one the pass's output before any
        ``tanh``) for ``x``, laid out as the input the chain was made for."""
        outputs = [torch.empty(shape) for shape in self.shapes]
        lib = self.lib
        addresses = tuple(out.data_ptr() for out in outputs)
        _RUN(lib.sgemm, lib.get_threads, lib.set_threads, self.program, x.data_ptr(), addresses)
        return outputs


def chain_key(x: Tensor, first: int | None) -> tuple[Any, ...] | None:
    """The key of ``x``'s layout among a stack's chains (shape, strides, address's offset from
    64 bytes, members, torch's threads), or None where no chain can run it (not a float32 CPU
    tensor, or a gradient wanted)."""
    if not (x.is_cpu and x.dtype is torch.float32) or x.requires_grad:
        return None
    return x.shape, x.stride(), x.data_ptr() % 64, first, torch.get_num_threads()


def make_chain(
    weights: Sequence[Tensor],
    biases: Sequence[Tensor],
    x: Tensor,
    hidden_relu: bool = True,
) -> ForwardChain | None:
    """The chain of the layers ``biases[l] + x W[l]`` (``weights`` ``(S, in, out)``, ReLU
    after all but the last when ``hidden_relu``) for inputs laid out as ``x`` ``(S, B, in)``,
    or None where some layer would not run as one of the chain's calls: its product on torch
    (its layout's probe failed), spread over threads, a ReLU not exact in the compiled call,
    or no OpenBLAS here."""
    lib = openblas_products.library()  # (through products: where they run torch's, so does this)
    if _RUN is None or lib is None or not openblas_products.fused_steps_exact():
        return None
    members, rows = x.shape[0], x.shape[1]
    rows_of_program, shapes = [], []
    a = x
    for layer, (w, b) in enumerate(zip(weights, biases, strict=True)):
        w, b = w.detach(), b.detach()
        last = layer == len(weights) - 1
        row = _column_row(a, w, b) if last else None
        if row is None:
            row = _sgemm_row(a, w, b, RELU if hidden_relu and not last else AS_IS)
        if row is None:
            return None
        rows_of_program.append(row)
        shapes.append((members, rows, w.shape[2]))
        a = torch.empty(shapes[-1])  # the next layer's input: packed, 64-byte aligned
    return ForwardChain(np.array(rows_of_program, dtype=np.int64), tuple(shapes), lib)


def _sgemm_row(a: Tensor, w: Tensor, b: Tensor, after: int) -> list[int] | None:
    plan = openblas_products.plan_of(a, w, b)
    if plan is None:
        return None
    ta, tb, rows, cols, inner, lda, stride_a, ldb, stride_b, stride_bias = plan
    members = a.shape[0]
    if openblas_products.spread_threads(members, members * rows * cols * inner) > 1:
        return None
    return [SGEMM, ta, tb, rows, cols, inner, lda, stride_a, w.data_ptr(), ldb, stride_b,
            b.data_ptr(), stride_bias, members, after]  # fmt: skip


def _column_row(a: Tensor, w: Tensor, b: Tensor) -> list[int] | None:
    """A one- or two-column last layer by :mod:`~navbench.agents.common.one_column`'s loop
    (packed input, weights and biases, as :func:`~navbench.agents.common.one_column.affine`
    takes them there), else None."""
    if not one_column.column_usable(b, a, w):
        return None
    if not (a.is_contiguous() and w.is_contiguous() and b.is_contiguous()):
        return None
    members, rows, inputs = a.shape
    width = w.shape[2]
    bias_first = int(rows * inputs * width >= one_column.TORCH_LOOP_BELOW)
    return [COLUMN, 0, 0, rows, width, inputs, 0, 0, w.data_ptr(), 0, 0, b.data_ptr(), 0,
            members, bias_first]  # fmt: skip
