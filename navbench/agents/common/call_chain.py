"""A run of a stacked MLP's calls -- compiled BLAS products (OpenBLAS's or torch's MKL's), the
narrow layer's loop, bias-gradient sums -- made from one compiled function: the same calls
with the same arguments as made one by one from Python, so the same numbers, without the
Python between them.

A :class:`Chain` is a program of rows (int64), one call each, prepared once for one layout of
its operands (:mod:`~navbench.agents.common.forward_chain` and
:mod:`~navbench.agents.common.backward_chain` make them). A row's operands are addresses: a
weight's, fixed in the row (valid while the network's storage is), or an entry of the table of
addresses the caller passes at each run (the inputs, the gradient buffers, fresh outputs).

Where a row's product is big enough to spread its members over torch's threads (as
:func:`~navbench.agents.common.openblas_products.product` does), the whole chain spreads: each
thread runs every row for its own run of consecutive members, in one parallel region. Every
row works on members independently, so a member's calls are those of the one-thread chain;
what goes is a parallel region per big product, and the one-thread time of the rows too small
to spread on their own (an 18-wide first layer, the narrow loop, the sums). On an AMD EPYC Zen
5 at two threads, eight TD3 agents' critic pass at batch 32 took 67 us in place of 113, and its
backward 154 in place of 191.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from torch import Tensor

from navbench.agents.common import openblas_products
from navbench.agents.common.openblas_calls import AS_IS, Library, member_run
from navbench.compiled import AVAILABLE, _jit, floats_at, prange, set_threads, spread

try:
    from numba import carray
except ImportError:  # pragma: no cover - numba is a dependency; calls are then made one by one
    carray = None

#: What a row runs: a compiled BLAS product (then ``after``: see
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


def _shifted(address, floats):  # type: ignore[no-untyped-def]
    """``address`` moved on by ``floats`` floats, or 0 (no operand) left as it is."""
    return address + 4 * floats if address != 0 else address


def _run_rows(address, getter, setter, program, table, first, count):  # type: ignore[no-untyped-def]
    """Each row of ``program`` in turn for members ``first .. first + count - 1`` of its
    stacks, on this thread, its operands' addresses from ``table`` (a tuple of int64) or the
    row itself, moved on to member ``first`` by the row's strides (the outputs, gates and the
    loops' operands are packed)."""
    for r in range(program.shape[0]):
        row = program[r]
        m, n, k = row[_M], row[_N], row[_K]
        a, c = _at(row, _A_AT, table), _at(row, _C_AT, table)
        if row[_KIND] == SGEMM:
            b, bias, gate = (
                _at(row, _B_AT, table),
                _at(row, _BIAS_AT, table),
                _at(row, _GATE_AT, table),
            )
            _stacked(
                address, getter, setter, row[_TA], row[_TB], m, n, k,
                _shifted(a, first * row[_SA]), row[_LDA], row[_SA],
                _shifted(b, first * row[_SB]), row[_LDB], row[_SB],
                _shifted(bias, first * row[_SBIAS]), row[_SBIAS], _shifted(c, first * m * n),
                count, row[_AFTER], _shifted(gate, first * m * n), 1,
            )  # fmt: skip
        elif row[_KIND] == COLUMN:
            b, bias = _at(row, _B_AT, table), _at(row, _BIAS_AT, table)
            _one_column(
                carray(floats_at(_shifted(a, first * m * k)), (count, m, k)),
                carray(floats_at(_shifted(b, first * k * n)), (count, k, n)),
                carray(floats_at(_shifted(bias, first * n)), (count, 1, n)),
                carray(floats_at(_shifted(c, first * m * n)), (count, m, n)),
                row[_AFTER] != 0,
            )
        else:
            _column_sums(_shifted(a, first * m * n), _shifted(c, first * n), count, m, n)


def _run_parts(address, getter, setter, program, table, members, parts):  # type: ignore[no-untyped-def]
    """The whole program for ``parts`` runs of its ``members`` consecutive members at once,
    each run on one of numba's threads (one parallel region for the chain: each member's calls
    are those of the one-thread program, on whichever thread)."""
    for part in prange(parts):
        first, count = member_run(members, parts, part)
        if count > 0:
            _run_rows(address, getter, setter, program, table, first, count)


#: The program's kernel on this thread, and spread over numba's threads.
_RUN: Any = None
_RUN_SPREAD: Any = None
if AVAILABLE and carray is not None:
    from navbench.agents.common.column_sums import _column_sums
    from navbench.agents.common.one_column import _one_column
    from navbench.agents.common.openblas_calls import _CALLS

    _stacked = _CALLS[0]
    _at, _shifted = _jit(_at), _jit(_shifted)
    _RUN = _run_rows = _jit(_run_rows)
    _RUN_SPREAD = spread(_run_parts)


def packed(*tensors: Tensor) -> bool:
    """Whether every tensor is a contiguous float32 CPU tensor that wants no gradient: one a
    compiled kernel may read and write by its address."""
    return all(
        t.is_cpu and t.dtype is torch.float32 and t.is_contiguous() and not t.requires_grad
        for t in tensors
    )


def library() -> Library | None:
    """The BLAS library that chains call (OpenBLAS or torch's MKL), or None where there are no
    chains: no compiled calls, or the products run torch's
    (:func:`~navbench.agents.common.openblas_products.active`)."""
    if _RUN is None or not openblas_products.fused_steps_exact():
        return None
    return openblas_products.active()


@dataclass(frozen=True)
class Chain:
    """A program of calls (rows of int64), the shapes of the fresh outputs a run makes (table
    entries after the caller's), and the library called."""

    program: np.ndarray
    fresh: tuple[tuple[int, ...], ...]
    lib: Library
    #: numba's threads the chain spreads its members over (the most any row's product would)
    threads: int
    #: the members every row computes (0: no rows)
    members: int

    @classmethod
    def of(cls, rows: list[list[int]], fresh: list[tuple[int, ...]], lib: Library) -> Chain:
        """The chain of program ``rows`` (from :func:`program_row`, :func:`sgemm_row`)."""
        program = np.array(rows, dtype=np.int64).reshape(len(rows), _WIDTH)
        threads = int(program[:, _PARTS].max(initial=1))
        members = int(program[0, _MEMBERS]) if rows else 0
        return cls(program, tuple(fresh), lib, threads, members)

    def run(self, table: tuple[int, ...]) -> list[Tensor]:
        """Run the program with the caller's addresses ``table``; returns the fresh outputs
        (their addresses follow the caller's in the table the rows index)."""
        outputs = [torch.empty(shape, dtype=torch.float32, device="cpu") for shape in self.fresh]
        lib = self.lib
        table = (*table, *(out.data_ptr() for out in outputs))
        if self.members == 0:
            return outputs
        if self.threads > 1:
            set_threads(self.threads)  # (starts numba's thread pool if need be)
            _RUN_SPREAD(lib.sgemm, lib.get_threads, lib.set_threads, self.program, table,
                        self.members, self.threads)  # fmt: skip
        else:
            _RUN(lib.sgemm, lib.get_threads, lib.set_threads, self.program, table, 0,
                 self.members)  # fmt: skip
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
    """The row of a compiled BLAS product with ``plan``
    (:func:`~navbench.agents.common.openblas_products.plan_of`), its members spread over
    torch's threads as :func:`~navbench.agents.common.openblas_products.product` would."""
    ta, tb, rows, cols, inner, lda, stride_a, ldb, stride_b, stride_bias = plan
    parts = openblas_products.spread_threads(members, members * rows * cols * inner)
    return program_row(
        SGEMM, TA=ta, TB=tb, M=rows, N=cols, K=inner, LDA=lda, SA=stride_a, LDB=ldb,
        SB=stride_b, SBIAS=stride_bias, MEMBERS=members, AFTER=after, PARTS=parts, **operands,
    )  # fmt: skip
