"""A run of a stacked MLP's calls -- OpenBLAS products, the narrow layer's loop, bias-gradient
sums -- made from one compiled function: the same calls with the same arguments as made one by
one from Python, so the same numbers, without the Python between them.

A :class:`Chain` is a program of rows (int64), one call each, prepared once for one layout of
its operands (:mod:`~navbench.agents.common.forward_chain` and
:mod:`~navbench.agents.common.backward_chain` make them). A row's operands are addresses: a
weight's, fixed in the row (valid while the network's storage is), or an entry of the table of
addresses the caller passes at each run (the inputs, the gradient buffers, fresh outputs).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from torch import Tensor

from navbench.agents.common import openblas_products
from navbench.agents.common.openblas_calls import AS_IS, Library
from navbench.compiled import AVAILABLE, _jit, floats_at, renamed, set_threads

try:
    from numba import carray
except ImportError:  # pragma: no cover - numba is a dependency; calls are then made one by one
    carray = None

#: What a row runs: an OpenBLAS product (then ``after``: see
#: :data:`~navbench.agents.common.openblas_calls.AS_IS`), one_column's loop, column_sums' loop.
SGEMM, COLUMN, COLUMN_SUMS = 0, 1, 2
#: A row's numbers: the product's (as :func:`~navbench.agents.common.openblas_calls.
#: stacked_sgemm` takes them; for the loops, rows ``M``, columns ``N`` and inputs ``K``), then
#: each operand as a table index (``*_AT``, -1: none) or a fixed address (``*_ADDRESS``, used
#: where the index is -1; 0: none).
_NAMES = (
    "KIND", "TA", "TB", "M", "N", "K", "LDA", "SA", "LDB", "SB", "SBIAS", "MEMBERS", "AFTER",
    "PARTS", "A_AT", "A_ADDRESS", "B_AT", "B_ADDRESS", "BIAS_AT", "BIAS_ADDRESS", "C_AT",
    "C_ADDRESS", "GATE_AT", "GATE_ADDRESS",
)  # fmt: skip
_COLUMNS = {name: i for i, name in enumerate(_NAMES)}
(_KIND, _TA, _TB, _M, _N, _K, _LDA, _SA, _LDB, _SB, _SBIAS, _MEMBERS, _AFTER, _PARTS, _A_AT,
 _A_ADDRESS, _B_AT, _B_ADDRESS, _BIAS_AT, _BIAS_ADDRESS, _C_AT, _C_ADDRESS, _GATE_AT,
 _GATE_ADDRESS) = range(len(_NAMES))  # fmt: skip
_WIDTH = len(_NAMES)


def _at(row, column, table):  # type: ignore[no-untyped-def]
    """The operand of ``row`` whose index is in ``column`` (its fixed address follows it)."""
    index = row[column]
    return table[index] if index >= 0 else row[column + 1]


def _run_rows(address, getter, setter, program, table):  # type: ignore[no-untyped-def]
    """Each row of ``program`` in turn, its operands' addresses from ``table`` (a tuple of
    int64) or the row itself."""
    for r in range(program.shape[0]):
        row = program[r]
        a, c = _at(row, _A_AT, table), _at(row, _C_AT, table)
        members, m, n, k = row[_MEMBERS], row[_M], row[_N], row[_K]
        if row[_KIND] == SGEMM:
            b, bias, gate = (
                _at(row, _B_AT, table),
                _at(row, _BIAS_AT, table),
                _at(row, _GATE_AT, table),
            )
            if row[_PARTS] > 1:
                _spread(
                    address, getter, setter, row[_TA], row[_TB], m, n, k, a, row[_LDA], row[_SA],
                    b, row[_LDB], row[_SB], bias, row[_SBIAS], c, members, row[_AFTER], gate,
                    row[_PARTS],
                )  # fmt: skip
            else:
                _stacked(
                    address, getter, setter, row[_TA], row[_TB], m, n, k, a, row[_LDA], row[_SA],
                    b, row[_LDB], row[_SB], bias, row[_SBIAS], c, members, row[_AFTER], gate, 1,
                )  # fmt: skip
        elif row[_KIND] == COLUMN:
            _one_column(
                carray(floats_at(a), (members, m, k)),
                carray(floats_at(_at(row, _B_AT, table)), (members, k, n)),
                carray(floats_at(_at(row, _BIAS_AT, table)), (members, 1, n)),
                carray(floats_at(c), (members, m, n)),
                row[_AFTER] != 0,
            )
        else:
            _column_sums(a, c, members, m, n)


def _on_one_thread(kernel: Any) -> Any:
    """``kernel`` (a plain function) with the spread products' calls made by the one-thread
    build, under its own name (its own numba cache entry): a compiled function that calls a
    parallel one crashed where numba's thread pool had not started, even when the call was not
    reached (numba 0.68), and the pool is started only where products spread (see
    :func:`~navbench.compiled.launch_threads` for why not always)."""
    return _jit(renamed(kernel, "on_one_thread", _spread=kernel.__globals__["_stacked"]))


#: The program's kernel for chains that spread no product, and for those that do.
_RUN: Any = None
_RUN_SPREAD: Any = None
if AVAILABLE and carray is not None:
    from navbench.agents.common.column_sums import _column_sums
    from navbench.agents.common.one_column import _one_column
    from navbench.agents.common.openblas_calls import _CALLS

    _stacked, _spread = _CALLS
    _at = _jit(_at)
    _RUN, _RUN_SPREAD = _on_one_thread(_run_rows), _jit(_run_rows)


def packed(*tensors: Tensor) -> bool:
    """Whether every tensor is a contiguous float32 CPU tensor that wants no gradient: one a
    compiled kernel may read and write by its address."""
    return all(
        t.is_cpu and t.dtype is torch.float32 and t.is_contiguous() and not t.requires_grad
        for t in tensors
    )


def library() -> Library | None:
    """The OpenBLAS that chains call, or None where there are no chains: no compiled calls, or
    the products run torch's (:func:`~navbench.agents.common.openblas_products.library`)."""
    if _RUN is None or not openblas_products.fused_steps_exact():
        return None
    return openblas_products.library()


@dataclass(frozen=True)
class Chain:
    """A program of calls (rows of int64), the shapes of the fresh outputs a run makes (table
    entries after the caller's), and the library called."""

    program: np.ndarray
    fresh: tuple[tuple[int, ...], ...]
    lib: Library
    #: the most of numba's threads a row spreads its members over
    threads: int

    @classmethod
    def of(cls, rows: list[list[int]], fresh: list[tuple[int, ...]], lib: Library) -> Chain:
        """The chain of program ``rows`` (from :func:`program_row`, :func:`sgemm_row`)."""
        program = np.array(rows, dtype=np.int64).reshape(len(rows), _WIDTH)
        threads = int(program[:, _PARTS].max(initial=1))
        return cls(program, tuple(fresh), lib, threads)

    def run(self, table: tuple[int, ...]) -> list[Tensor]:
        """Run the program with the caller's addresses ``table``; returns the fresh outputs
        (their addresses follow the caller's in the table the rows index)."""
        outputs = [torch.empty(shape, dtype=torch.float32, device="cpu") for shape in self.fresh]
        lib = self.lib
        table = (*table, *(out.data_ptr() for out in outputs))
        run = _RUN
        if self.threads > 1:
            set_threads(self.threads)  # (starts numba's thread pool if need be)
            run = _RUN_SPREAD
        run(lib.sgemm, lib.get_threads, lib.set_threads, self.program, table)
        return outputs


def program_row(kind: int, **numbers: int) -> list[int]:
    """A program row of ``kind``: the named numbers (``M``, ``A_AT``, ... as the columns are
    named), every other one 0 and every operand index -1."""
    values = [0] * _WIDTH
    values[_KIND] = kind
    for column in (_A_AT, _B_AT, _BIAS_AT, _C_AT, _GATE_AT):
        values[column] = -1
    for name, value in numbers.items():
        values[_COLUMNS[name]] = value
    return values


def sgemm_row(
    plan: tuple[int, ...], members: int, after: int = AS_IS, **operands: int
) -> list[int]:
    """The row of an OpenBLAS product with ``plan``
    (:func:`~navbench.agents.common.openblas_products.plan_of`), its members spread over
    torch's threads as :func:`~navbench.agents.common.openblas_products.product` would."""
    ta, tb, rows, cols, inner, lda, stride_a, ldb, stride_b, stride_bias = plan
    parts = openblas_products.spread_threads(members, members * rows * cols * inner)
    return program_row(
        SGEMM, TA=ta, TB=tb, M=rows, N=cols, K=inner, LDA=lda, SA=stride_a, LDB=ldb,
        SB=stride_b, SBIAS=stride_bias, MEMBERS=members, AFTER=after, PARTS=parts, **operands,
    )  # fmt: skip
