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
element in the inner index's order with fused multiply-adds, then add it to the bias), and
not for single rows, 18-wide outputs at batch 32 or inner sizes of 256 (summed in blocks),
which keep torch's. Each
member's product is its own single-threaded ``sgemm``, so a member's numbers never depend on
the stack around it or on the thread count.

A hidden layer's ReLU, or in the backward ReLU's gate, can run in the product's own compiled
call (``relu=``, ``gate=`` of :func:`product`): exact steps, checked once per process against
torch's ``relu_`` and ``threshold_backward`` (:func:`fused_steps_exact`).

Where OpenBLAS's AVX-512 kernels are not taken (Intel's CPUs, where MKL runs AVX-512 itself;
CPUs without AVX-512), the same compiled calls go to torch's own MKL
(:mod:`~navbench.agents.common.mkl_calls`): its kernels, without the Python between the
products (the fused steps and the chained passes), under the same probes.

``NAVBENCH_BLAS=torch`` keeps every product on torch; ``NAVBENCH_BLAS=openblas`` tries
OpenBLAS on any AVX-512 CPU, Intel's too (the probes still decide; no MKL calls);
``NAVBENCH_BLAS=mkl`` takes torch's MKL's calls on any CPU. :func:`kernels` says what runs.
"""

from __future__ import annotations

import threading
from collections.abc import Iterator
from contextlib import contextmanager
from functools import cache
from typing import Any

import torch
from torch import Tensor

from navbench.agents.common.openblas_calls import (
    AS_IS,
    GATED,
    RELU,
    Library,
    library,
    run_after,
    stacked_sgemm,
)
from navbench.compiled import set_threads

#: Products with fewer multiply-adds than this stay on torch (the call costs more than
#: OpenBLAS saves).
MIN_MULTIPLY_ADDS = 1 << 15
#: Products with at least this many multiply-adds spread their members over torch's threads
#: (smaller ones ran no faster on two: starting the threads costs what the second one saves).
SPREAD_MIN_MULTIPLY_ADDS = 1 << 21
_NO_TRANS, _TRANS = 111, 112
#: OpenBLAS's sizes and offsets are 32-bit integers (scipy-openblas32).
_BLASINT_END = 1 << 31
_F32 = torch.float32

#: A layout as the floor records it: shape and strides (None: no such operand).
Layout = tuple[tuple[int, ...], tuple[int, ...]] | None
#: Each layout's call arguments (None: torch's product), decided once per process.
_plans: dict[tuple[Any, ...], tuple[int, ...] | None] = {}
#: While the floor records a step's products: the layouts of ``(bias, out, a, b)`` of each
#: product run on OpenBLAS (see :func:`recording`).
_recorded: list[tuple[Layout, Layout, Layout, Layout]] | None = None
#: Whether a probe is running (its torch products are not the step's).
_probing = False
#: ``on`` inside :func:`torch_products` (per Python thread): every product torch's.
_torch_only = threading.local()


def active() -> Library | None:
    """The library the products and chains use now on this Python thread: :func:`library`,
    or None (torch's products) inside :func:`torch_products`."""
    return None if getattr(_torch_only, "on", False) else library()


@contextmanager
def torch_products() -> Iterator[None]:
    """On this Python thread, every product inside torch's own and no chain run (chains made
    before stay unused; a network first run inside keeps none for that layout): the baseline
    of a comparison in the process that also runs the compiled calls (``navbench bench
    blas``)."""
    before = getattr(_torch_only, "on", False)
    _torch_only.on = True
    try:
        yield
    finally:
        _torch_only.on = before


def kernels() -> str:
    """Which kernels the stacked products run on here: ``"torch"``, or the compiled calls'
    library (OpenBLAS's, named with version and kernel set, or torch's MKL, with its version)
    for the layouts whose probes pass and torch's for the rest."""
    lib = active()
    return "torch" if lib is None else f"{lib.description}, where equal to torch's; else torch"


def product(
    a: Tensor,
    b: Tensor,
    bias: Tensor | None = None,
    out: Tensor | None = None,
    relu: bool = False,
    gate: Tensor | None = None,
) -> Tensor:
    """``bias + a @ b`` for each member of ``(S, M, K)`` and ``(S, K, N)`` stacks (``bias``
    ``(S, 1, N)`` or None), the numbers of torch's ``baddbmm`` / ``bmm``, into ``out`` if
    given; on OpenBLAS where this layout's probe passed, every operand is a float32 CPU tensor
    (``out`` ``(S, M, N)``) and no gradient is wanted (autograd records torch's products).

    With ``relu``, the product then goes through torch's ``relu_``; with ``gate`` (a ReLU's
    output, shaped like the product), through ReLU's backward, torch's ``threshold_backward``
    at 0 (zero where ``gate <= 0``): in the same compiled call on OpenBLAS (exact elementwise
    steps, so the numbers are torch's either way)."""
    lib = active()
    plan = None if lib is None else _plan_for(lib, a, b, bias, out)
    if plan is not None and gate is not None and not _packed_like(gate, a, b):
        plan = None
    if plan is None:
        c = torch.bmm(a, b, out=out) if bias is None else torch.baddbmm(bias, a, b, out=out)
        if relu:
            torch.relu_(c)
        if gate is not None:
            relu_backward_(c, gate)
        return c
    if _recorded is not None:
        _recorded.append((_layout(bias), _layout(out), _layout(a), _layout(b)))
    after = GATED if gate is not None else RELU if relu else AS_IS
    if after == AS_IS or fused_steps_exact():
        return _run(lib, plan, a, b, bias, out, after, gate)  # type: ignore[arg-type]
    c = _run(lib, plan, a, b, bias, out)  # type: ignore[arg-type]
    return torch.relu_(c) if gate is None else relu_backward_(c, gate)


def relu_backward_(grad: Tensor, gate: Tensor) -> Tensor:
    """``grad`` through ReLU's backward in place (torch's ``threshold_backward`` at 0: zero
    where ``gate``, the ReLU's output, is ``<= 0``); returns ``grad``."""
    return _threshold_backward(grad, gate, 0, grad_input=grad)


_threshold_backward = torch.ops.aten.threshold_backward.grad_input


def plan_of(
    a: Tensor, b: Tensor, bias: Tensor | None = None, out: Tensor | None = None
) -> tuple[int, ...] | None:
    """The sizes, flags and strides of the OpenBLAS call that :func:`product` makes for these
    operands (``(trans_a, trans_b, rows, cols, inner, lda, stride_a, ldb, stride_b,
    stride_bias)``, strides in floats), decided once per process and layout; None where it
    runs torch's product."""
    lib = active()
    return None if lib is None else _plan_for(lib, a, b, bias, out)


def _plan_for(
    lib: Library, a: Tensor, b: Tensor, bias: Tensor | None, out: Tensor | None
) -> tuple[int, ...] | None:
    key = _key(a, b, bias, out)
    if key is None:
        return None
    plan = _plans.get(key, ())
    if plan == ():
        plan = _plans[key] = _plan(lib, a, b, bias, out)
    return plan  # type: ignore[return-value]


def spread_threads(members: int, multiply_adds: int) -> int:
    """How many of torch's threads a stack of ``members`` products of ``multiply_adds`` in all
    spreads its members over (1: one call on this thread)."""
    if members > 1 and multiply_adds >= SPREAD_MIN_MULTIPLY_ADDS:
        return min(torch.get_num_threads(), members)
    return 1


@cache
def fused_steps_exact() -> bool:
    """Whether the compiled ReLU and ReLU's backward give torch's ``relu_`` and
    ``threshold_backward`` bit for bit here (signed zeros, NaNs, infinities, subnormals and
    random floats; once per process); where not, the products' results go through torch's."""
    edges = [0.0, -0.0, float("nan"), float("inf"), float("-inf"), 1e-40, -1e-40, 2.0, -3.0]
    values = torch.cat([torch.tensor(edges), torch.randn(119, generator=torch.Generator())])
    gate = values.roll(5)
    grad = torch.randn(values.numel(), generator=torch.Generator().manual_seed(1))
    relu, gated = values.clone(), grad.clone()
    run_after(relu, None, RELU)
    run_after(gated, gate, GATED)
    return _same_bits(relu, torch.relu_(values.clone())) and _same_bits(
        gated, torch.ops.aten.threshold_backward(grad, gate, 0)
    )


def _packed_like(gate: Tensor, a: Tensor, b: Tensor) -> bool:
    """Whether ``gate`` is a contiguous float32 CPU tensor of the product's shape."""
    return (
        gate.is_cpu
        and gate.dtype == _F32
        and gate.shape == (*a.shape[:2], b.shape[-1])
        and gate.is_contiguous()
    )


def _key(a: Tensor, b: Tensor, bias: Tensor | None, out: Tensor | None) -> tuple[Any, ...] | None:
    """The layout's key in :data:`_plans` (shapes, strides, addresses' offsets from 64 bytes,
    torch's threads), or None where the product is not OpenBLAS's to run: an operand not a
    float32 CPU tensor, ``out`` not ``(S, M, N)``, or a product autograd records."""
    if not (a.is_cpu and b.is_cpu and a.dtype == _F32 and b.dtype == _F32):
        return None
    recorded = torch.is_grad_enabled()  # by autograd, if an operand wants a gradient
    if recorded and (a.requires_grad or b.requires_grad):
        return None
    bias_key = out_key = None
    if bias is not None:
        if not (bias.is_cpu and bias.dtype == _F32) or (recorded and bias.requires_grad):
            return None
        bias_key = (bias.shape, bias.stride(), bias.data_ptr() % 64)
    if out is not None:
        if not (out.is_cpu and out.dtype == _F32) or out.shape != (*a.shape[:2], b.shape[-1]):
            return None
        if recorded and out.requires_grad:
            return None
        out_key = (out.stride(), out.data_ptr() % 64)
    return (
        a.shape, a.stride(), a.data_ptr() % 64, b.shape, b.stride(), b.data_ptr() % 64,
        bias_key, out_key, torch.get_num_threads(),
    )  # fmt: skip


@contextmanager
def recording() -> Iterator[list[tuple[Layout, Layout, Layout, Layout]]]:
    """Record the layouts ``(bias, out, a, b)`` of the products run on OpenBLAS inside the
    block (for the floor, :mod:`navbench.bench.floor`)."""
    global _recorded
    _recorded = layouts = []
    try:
        yield layouts
    finally:
        _recorded = None


def recording_products() -> bool:
    """Whether :func:`recording` is recording products now (a caller that would make
    OpenBLAS calls of its own then goes through :func:`product`)."""
    return _recorded is not None


def probing() -> bool:
    """Whether a probe is running now (the floor leaves its torch products out)."""
    return _probing


def replay(bias: Tensor | None, out: Tensor | None, a: Tensor, b: Tensor) -> Tensor:
    """:func:`product` with the operands in the order :func:`recording` gives them."""
    return product(a, b, bias, out)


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
    if ops[0] is None or ops[1] is None:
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
    if max(*plan[2:], rows * cols) * members >= _BLASINT_END:  # OpenBLAS's 32-bit sizes
        return None
    global _probing
    _probing = True
    try:
        return plan if _probes_pass(lib, plan, a, b, bias, out) else None
    finally:
        _probing = False


def _probes_pass(
    lib: Library, plan: tuple[int, ...], a: Tensor, b: Tensor, bias: Tensor | None,
    out: Tensor | None,
) -> bool:  # fmt: skip
    """Whether OpenBLAS gives torch's product bit for bit on two random inputs in the call's
    layouts and alignments, and a lone member its row of the stack."""
    generator = torch.Generator().manual_seed(a.shape[1] * b.shape[2] + a.shape[2])
    for _ in range(2):
        x, y = _like(a, generator), _like(b, generator)
        z = None if bias is None else _like(bias, generator)
        into = None if out is None else _like(out, generator)
        want = torch.bmm(x, y) if z is None else torch.baddbmm(z, x, y)
        got = _run(lib, plan, x, y, z, into)
        lone = _run(lib, plan, x[-1:], y[-1:], None if z is None else z[-1:], None)
        if not (_same_bits(got, want) and _same_bits(lone[0], got[-1])):
            return False
    return True


def _same_bits(x: Tensor, y: Tensor) -> bool:
    """Equal bit for bit (``torch.equal`` takes -0.0 for 0.0)."""
    return torch.equal(x.contiguous().view(torch.int32), y.contiguous().view(torch.int32))


def _like(t: Tensor, generator: torch.Generator) -> Tensor:
    """Random floats in ``t``'s shape and strides, at its address's offset from 64 bytes."""
    extent = 1 + sum((n - 1) * s for n, s in zip(t.shape, t.stride(), strict=True))
    storage = torch.randn(extent + 16, generator=generator, dtype=torch.float32)
    shift = (t.data_ptr() - storage.data_ptr()) % 64 // 4
    return storage.as_strided(t.shape, t.stride(), shift)


def _run(
    lib: Library,
    plan: tuple[int, ...],
    a: Tensor,
    b: Tensor,
    bias: Tensor | None,
    out: Tensor | None,
    after: int = AS_IS,
    gate: Tensor | None = None,
) -> Tensor:
    ta, tb, rows, cols, inner, lda, stride_a, ldb, stride_b, stride_bias = plan
    members = a.shape[0]
    c = torch.empty(members, rows, cols, dtype=torch.float32) if out is None else out
    threads = spread_threads(members, members * rows * cols * inner)
    if threads > 1:
        set_threads(threads)
    stacked_sgemm(
        lib, ta, tb, rows, cols, inner, a.data_ptr(), lda, stride_a, b.data_ptr(), ldb,
        stride_b, 0 if bias is None else bias.data_ptr(), stride_bias, c.data_ptr(), members,
        after, 0 if gate is None else gate.data_ptr(), spread_over=threads,
    )  # fmt: skip
    return c
