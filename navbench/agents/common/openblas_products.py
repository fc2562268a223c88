"""The stacked networks' products on OpenBLAS's AVX-512 kernels where torch's MKL runs AVX2,
with torch's numbers.

MKL picks its AVX-512 code for Intel CPUs only. On an AMD EPYC with AVX-512 (Zen 5, 2 cores)
torch's MKL (2024.2) ran products at about 100 GFLOP/s on one thread whatever their size,
AVX2's peak there (``MKL_ENABLE_INSTRUCTIONS=AVX512`` changed nothing), while OpenBLAS's
SkylakeX kernels ran a 1 024-square product at 240 GFLOP/s and the learners' ``(16, 32, 128)
x (16, 128, 128)`` stacks in half torch's time. navbench loads its own OpenBLAS with those
kernels named (:mod:`~navbench.agents.common.openblas_calls`; that machine's environment
pinned numpy's OpenBLAS to its AVX2 kernels, ``OPENBLAS_CORETYPE=Haswell``).

The numbers stay torch's. A product goes to OpenBLAS only where a probe of its exact layout
(stack size, rows, columns, inner size, strides, bias) found OpenBLAS's result equal to
torch's ``bmm`` / ``baddbmm`` bit for bit on random inputs, once per process and layout. On
that CPU it did for the networks' 128-wide products at batches 32 to 128 (both sum each
element in the inner index's order with fused multiply-adds, the bias first), and not for
single rows, 18-wide outputs at batch 32 or inner sizes over 192, which keep torch's. Each
member's product is its own single-threaded ``sgemm``, so a member's numbers never depend on
the stack around it or on the thread count.

``NAVBENCH_BLAS=torch`` keeps every product on torch; ``NAVBENCH_BLAS=openblas`` tries
OpenBLAS on any AVX-512 CPU, Intel's too (the probes still decide). :func:`kernels` says
what runs.
"""

from __future__ import annotations

from typing import Any

import torch
from torch import Tensor

from navbench.agents.common.openblas_calls import Library, library, stacked_sgemm
from navbench.compiled import set_threads

#: Products with fewer multiply-adds than this stay on torch (the call costs more than
#: OpenBLAS saves).
MIN_MULTIPLY_ADDS = 1 << 15
#: Products with at least this many multiply-adds spread their members over torch's threads
#: (smaller ones ran no faster on two: starting the threads costs what the second one saves).
SPREAD_MIN_MULTIPLY_ADDS = 1 << 21
_NO_TRANS, _TRANS = 111, 112

#: A layout as the floor records it: shape and strides (None: no bias).
Layout = tuple[tuple[int, ...], tuple[int, ...]] | None
#: Each layout's call arguments (None: torch's product), decided once per process.
_plans: dict[tuple[Any, ...], tuple[int, ...] | None] = {}
#: While the floor records a step's products (:mod:`navbench.bench.floor`): the layouts of
#: ``(bias, a, b)`` of each product run on OpenBLAS.
recorded: list[tuple[Layout, Layout, Layout]] | None = None


def kernels() -> str:
    """Which kernels the stacked products run on here: ``"torch"``, or OpenBLAS's (named,
    with version and kernel set) for the layouts whose probes pass and torch's for the rest."""
    lib = library()
    return "torch" if lib is None else f"{lib.description}, where equal to torch's; else torch"


def product(a: Tensor, b: Tensor, bias: Tensor | None = None, out: Tensor | None = None) -> Tensor:
    """``bias + a @ b`` for each member of ``(S, M, K)`` and ``(S, K, N)`` stacks (``bias``
    ``(S, 1, N)`` or None), the numbers of torch's ``baddbmm`` / ``bmm``, into ``out`` if
    given (``(S, M, N)``); on OpenBLAS where this layout's probe passed and no gradient is
    wanted (autograd records torch's products)."""
    lib = library()
    plan = None
    if lib is not None and a.is_cpu and a.dtype == torch.float32 and not _graphed(a, b, bias):
        key = (
            a.shape, a.stride(), b.shape, b.stride(),
            None if bias is None else (bias.shape, bias.stride()),
            None if out is None else out.stride(),
        )  # fmt: skip
        plan = _plans.get(key, ())
        if plan == ():
            plan = _plans[key] = _plan(lib, a, b, bias, out)
    if plan is None:
        if bias is not None:
            return torch.baddbmm(bias, a, b, out=out)
        return torch.bmm(a, b, out=out)
    if recorded is not None:
        recorded.append((_layout(bias), _layout(a), _layout(b)))
    return _run(lib, plan, a, b, bias, out)  # type: ignore[arg-type]


def _graphed(a: Tensor, b: Tensor, bias: Tensor | None) -> bool:
    """Whether autograd would record this product."""
    if not torch.is_grad_enabled():
        return False
    return a.requires_grad or b.requires_grad or (bias is not None and bias.requires_grad)


def replay(bias: Tensor | None, a: Tensor, b: Tensor) -> Tensor:
    """:func:`product` with ``baddbmm``'s argument order, as the floor replays it."""
    return product(a, b, bias)


def _layout(t: Tensor | None) -> Layout:
    return None if t is None else (tuple(t.shape), tuple(t.stride()))


def _operand(t: Tensor) -> tuple[int, int] | None:
    """``(transpose flag, leading dimension)`` of a ``(S, rows, cols)`` operand read in
    row-major order, or None if neither it nor its transpose is laid out that way."""
    rows, cols = t.shape[1], t.shape[2]
    s1, s2 = t.stride(1), t.stride(2)
    if (cols == 1 or s2 == 1) and (rows == 1 or s1 >= cols):
        return _NO_TRANS, s1 if rows > 1 else cols
    if (rows == 1 or s1 == 1) and (cols == 1 or s2 >= rows):
        return _TRANS, s2 if cols > 1 else rows
    return None


def _plan(
    lib: Library, a: Tensor, b: Tensor, bias: Tensor | None, out: Tensor | None
) -> tuple[int, ...] | None:
    """The call's sizes, flags and strides for this layout if it is worth a call and OpenBLAS
    gives torch's numbers for it (two random probes), else None."""
    members, rows, inner = a.shape
    cols = b.shape[2]
    ops = _operand(a), _operand(b)
    if ops[0] is None or ops[1] is None or b.dtype != torch.float32 or not b.is_cpu:
        return None
    if out is not None and not out.is_contiguous():
        return None
    if bias is not None and (bias.shape != (members, 1, cols) or bias.stride(2) != 1):
        return None
    if members * rows * cols * inner < MIN_MULTIPLY_ADDS:
        return None
    (ta, lda), (tb, ldb) = ops
    stride_a = a.stride(0) if members > 1 else rows * inner
    stride_b = b.stride(0) if members > 1 else inner * cols
    stride_bias = 0 if bias is None else (bias.stride(0) if members > 1 else cols)
    plan = (ta, tb, rows, cols, inner, lda, stride_a, ldb, stride_b, stride_bias)
    generator = torch.Generator().manual_seed(rows * cols + inner)
    for _ in range(2):
        x, y = _like(a, generator), _like(b, generator)
        z = None if bias is None else _like(bias, generator)
        want = torch.bmm(x, y) if z is None else torch.baddbmm(z, x, y)
        got = _run(lib, plan, x, y, z, None)
        lone = _run(lib, plan, x[-1:], y[-1:], None if z is None else z[-1:], None)
        if not (torch.equal(got, want) and torch.equal(lone[0], got[-1])):
            return None
    return plan


def _like(t: Tensor, generator: torch.Generator) -> Tensor:
    """Random floats in ``t``'s shape and strides."""
    extent = 1 + sum((n - 1) * s for n, s in zip(t.shape, t.stride(), strict=True))
    return torch.randn(extent, generator=generator).as_strided(t.shape, t.stride())


def _run(
    lib: Library,
    plan: tuple[int, ...],
    a: Tensor,
    b: Tensor,
    bias: Tensor | None,
    out: Tensor | None,
) -> Tensor:
    ta, tb, rows, cols, inner, lda, stride_a, ldb, stride_b, stride_bias = plan
    members = a.shape[0]
    c = torch.empty(members, rows, cols) if out is None else out
    threads = 1
    if members > 1 and members * rows * cols * inner >= SPREAD_MIN_MULTIPLY_ADDS:
        threads = min(torch.get_num_threads(), members)
        if threads > 1:
            set_threads(threads)
    stacked_sgemm(
        lib.sgemm, ta, tb, rows, cols, inner, a.data_ptr(), lda, stride_a, b.data_ptr(), ldb,
        stride_b, 0 if bias is None else bias.data_ptr(), stride_bias, c.data_ptr(), members,
        spread_over=threads,
    )  # fmt: skip
    return c
