"""Adam's step as one compiled pass, with the square roots of torch's own CPU ``sqrt_``.

:mod:`~navbench.agents.common.adam_kernels` makes a step three passes over buffers as long as
all the parameters -- its moments loop, torch's ``sqrt_``, its apply loop -- because torch's
CPU square root is not the correctly rounded one. torch built with MKL calls MKL's vector math
(``vsSqrt``) for it, and on an AMD CPU MKL runs its generic SSE kernel
(``mkl_vml_kernel_sSqrt_EXHAynn`` in torch 2.13's library): an ``rsqrtps`` estimate ``r`` and
one Newton step in float32 operations, each rounded on its own (no fused multiply-adds),

    y = x r,  h = r / 2,  e = 1/2 - y h,  y1 = y e + y,  h1 = e h + h,  root = (x - y1 y1) h1 + y1

for positive normal ``x`` up to ``0x7f7ff000``, and its exact path for the rest (zeros,
subnormals, infinities, NaNs; negatives give ``+NaN``). On an AMD EPYC Zen 5 that put 16 % of
random floats one ulp from the correctly rounded root, and it was most of Adam's time: 109 us
of a 305 000-float step on one thread.

:func:`_roots` does the same steps, sixteen floats at a time, with the same instruction for
the estimate (``rsqrtps``, four lanes at a time: the estimate is the CPU's own, not a formula,
so the steps agree only where it does) and, for the groups holding a lane that needs it, the
CPU's exact square root (``sqrtps``, as inline assembly: :func:`_exact_roots` says why); on
that CPU it gave torch's ``sqrt_`` for every one of the 2^32 float32 bit patterns (a test
marked ``exhaustive`` checks all of them). Zeros, common in a training's second moments (dead
units), stay on the estimate path: on the 305 168 second moments of eight TD3 critics after
3 000 steps this took 42-59 us on one thread, eight at a time with the exact root of every
lane 81-95 us (alternating, same CPU). A step then walks the buffers once, in blocks
of :data:`BLOCK` floats that stay in the core's cache: the moments loop over the block, its
roots, the apply loop over it (the same compiled loops, on slices), blocks spread over
numba's threads as torch's threads are set. Whether this machine's torch agrees is checked
once per process (:func:`root_kind`: the roots of :func:`root_probe`'s floats, then whole
steps against torch's operations); where neither this kernel's roots nor the correctly
rounded ones (below) are torch's, the three passes run. Elementwise, so a member's numbers
never depend on the others or on the thread count.

Where torch's ``sqrt`` is the correctly rounded one instead (the CPU's own instruction: torch
without MKL, or an MKL kernel that rounds correctly, as Intel's may), the same pass takes
those roots (:data:`CORRECT`, a compiled loop of LLVM's ``sqrt``, with the CPU's NaN for a
negative or MKL's +NaN: :data:`CORRECT_MKL_NAN`); :func:`root_kind` says
which kind, if either, gives torch's numbers here. This AMD machine's torch is MKL's SSE
kernel, so the correctly rounded kinds are checked here against float64's rounded roots and
the three passes with such a root in the middle, not against this torch. Neither kind's code
for a negative can show in a step (a second moment is never negative): only the roots' probe
tells them apart.
"""

from __future__ import annotations

import math
import platform
from functools import cache, partial
from typing import Any

import numpy as np
import torch

from navbench.agents.common import adam_kernels
from navbench.agents.common.adam_kernels import TINY, Buffer, as_array, f32, kernel_for_threads
from navbench.compiled import AVAILABLE, _jit, prange, spread

#: Floats per block: the six float32 buffers' blocks (96 KiB) stay in a core's L2 cache.
BLOCK = 4096
#: The lanes of one :func:`_roots_at` call (four ``rsqrtps`` estimates).
LANES = 16
#: x's bits plus this, as a signed 32-bit integer, above :data:`_RARE_ABOVE`: the lanes MKL's
#: kernel sends to its exact path (everything but positive normal floats up to 0x7f7ff000);
#: :func:`_roots_at` takes the zeros among them itself.
_RARE_SHIFT, _RARE_ABOVE = 0x7F800000, -0x01001000
_POSITIVE_NAN = 0x7FC00000
_MAGNITUDE = 0x7FFFFFFF  # a float's bits but its sign


def _inline_assembly() -> bool:
    """Whether LLVM can assemble inline assembly here: its native parser, which numba does not
    start itself, started now (at import, before any kernel here compiles: LLVM aborts the
    process on inline assembly it cannot parse)."""
    try:
        import llvmlite.binding as llvm

        llvm.initialize_native_asmparser()
    except (AttributeError, RuntimeError):  # an llvmlite without it: the three passes run
        return False
    return True


#: Whether LLVM takes the inline assembly of :func:`_exact_roots` here.
_ASSEMBLY = AVAILABLE and _inline_assembly()

if AVAILABLE:
    from llvmlite import ir
    from numba import types
    from numba.extending import intrinsic

    def _declared(builder: Any, name: str, vector: Any) -> Any:
        """The LLVM intrinsic ``name`` of one ``vector`` argument and result, declared once."""
        try:
            return builder.module.get_global(name)
        except KeyError:
            return ir.Function(builder.module, ir.FunctionType(vector, [vector]), name=name)

    def _quads(builder: Any, x: Any, each: Any) -> Any:
        """``each`` (a function of one ``<4 x float>``) applied to the lanes of ``x`` four at
        a time, the results put back together in their order."""
        i32 = ir.IntType(32)

        def lanes(indices: range) -> Any:
            return ir.Constant(
                ir.VectorType(i32, len(indices)), [ir.Constant(i32, i) for i in indices]
            )

        parts = [each(builder.shuffle_vector(x, x, lanes(range(q, q + 4))))
                 for q in range(0, LANES, 4)]  # fmt: skip
        while len(parts) > 1:
            width = 2 * parts[0].type.count
            parts = [builder.shuffle_vector(low, high, lanes(range(width)))
                     for low, high in zip(parts[::2], parts[1::2], strict=True)]  # fmt: skip
        return parts[0]

    def _estimates(builder: Any, x: Any) -> Any:
        """``rsqrtps`` of the lanes of ``x``, four at a time (SSE's instruction, as in MKL's
        kernel, on every x86-64 CPU)."""
        estimate = _declared(builder, "llvm.x86.sse.rsqrt.ps", ir.VectorType(ir.FloatType(), 4))
        return _quads(builder, x, lambda quad: builder.call(estimate, [quad]))

    def _exact_roots(builder: Any, x: Any) -> Any:
        """The CPU's correctly rounded ``sqrtps`` of the lanes of ``x`` (four at a time), as
        integers, a negative lane's +NaN. The instruction is written as inline assembly, which
        LLVM cannot see into: with its own square root, LLVM (which takes any NaN for another)
        folded the +NaN chosen for negative lanes into the CPU's -NaN once the loop around it
        changed."""
        quad = ir.VectorType(ir.FloatType(), 4)
        kind = ir.FunctionType(quad, [quad])
        exact = _quads(builder, x, lambda q: builder.asm(kind, "sqrtps $1, $0", "=x,x", [q],
                                                        False, "sqrtps"))  # fmt: skip
        ints = ir.VectorType(ir.IntType(32), LANES)
        negative = builder.fcmp_ordered("<", x, ir.Constant(x.type, [0.0] * LANES))
        positive_nan = ir.Constant(ints, [_POSITIVE_NAN] * LANES)
        return builder.select(negative, positive_nan, builder.bitcast(exact, ints))

    @intrinsic
    def _roots_at(typingctx: Any, address: Any) -> Any:
        """MKL's SSE square root (the steps above) of the :data:`LANES` floats at
        ``address``, in place; the exact roots are taken only where a lane needs them."""
        sig = types.void(address)

        def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
            f32, i32 = ir.FloatType(), ir.IntType(32)
            floats, ints = ir.VectorType(f32, LANES), ir.VectorType(i32, LANES)

            def splat(kind: Any, value: Any) -> Any:
                vector = floats if kind is f32 else ints
                return ir.Constant(vector, [ir.Constant(kind, value)] * LANES)

            at = builder.inttoptr(args[0], ints.as_pointer())
            bits = builder.load(at, align=4)
            x = builder.bitcast(bits, floats)
            r = _estimates(builder, x)
            mul, add, sub, half = builder.fmul, builder.fadd, builder.fsub, splat(f32, 0.5)
            y, h = mul(x, r), mul(r, half)
            e = sub(half, mul(y, h))
            y1, h1 = add(mul(y, e), y), add(mul(e, h), h)
            root = builder.bitcast(add(mul(sub(x, mul(y1, y1)), h1), y1), ints)
            # a zero's root is itself (+0 or -0): zeros are common (a dead unit's second
            # moments), so they keep to this path, not the exact one
            zero = builder.icmp_unsigned("==", builder.and_(bits, splat(i32, _MAGNITUDE)),
                                         splat(i32, 0))  # fmt: skip
            root = builder.select(zero, bits, root)
            builder.store(root, at, align=4)
            shifted = builder.add(bits, splat(i32, _RARE_SHIFT))
            rare = builder.icmp_signed(">", shifted, splat(i32, _RARE_ABOVE))
            rare = builder.and_(rare, builder.not_(zero))
            mask = builder.bitcast(rare, ir.IntType(LANES))
            with builder.if_then(builder.icmp_unsigned("!=", mask, mask.type(0)), likely=False):
                builder.store(builder.select(rare, _exact_roots(builder, x), root), at, align=4)
            return context.get_dummy_value()

        return sig, codegen

    def _roots(values):  # type: ignore[no-untyped-def]
        """:func:`_roots_at` over the float32 array ``values`` in place (a last part of fewer
        than :data:`LANES` floats through a padded copy)."""
        whole = values.size - values.size % LANES
        address = values.ctypes.data
        for i in range(0, whole, LANES):
            _roots_at(address + 4 * i)
        if whole < values.size:
            rest = np.ones(LANES, dtype=np.float32)
            rest[: values.size - whole] = values[whole:]
            _roots_at(rest.ctypes.data)
            values[whole:] = rest[: values.size - whole]

    _roots = _jit(_roots)

    def _correct_roots(values, positive_nan):  # type: ignore[no-untyped-def]
        """The correctly rounded square roots of the float32 array ``values`` in place (the
        CPU's own instruction, LLVM's ``sqrt``), a negative's the CPU's NaN or, with
        ``positive_nan``, +NaN (MKL's, written through the bits: LLVM takes any NaN for
        another)."""
        bits = values.view(np.int32)
        for i in range(values.size):
            x = values[i]
            values[i] = np.sqrt(x)
            if positive_nan and x < 0:
                bits[i] = _POSITIVE_NAN

    _correct_roots = _jit(_correct_roots)
    _moments_one = adam_kernels._moments_kernels[0]
    _apply_one = adam_kernels._apply_kernels[0]

    def _step(grad, m, v, denom, lr, out, scalars, flags, block):  # type: ignore[no-untyped-def]
        """Each block of the buffers in turn (spread over numba's threads): the moments,
        ``denom``'s square roots in place, then the weight update (``scalars``: the moments'
        and the apply's float32 numbers; ``flags``: flush, raise zeros, accumulate, and the
        roots' kind: 0 MKL's SSE kernel, 1 correctly rounded, 2 that with MKL's +NaN)."""
        weight, beta2, value, tiny, bias2_sqrt, eps, alpha = scalars
        flush, raise_zeros, accumulate, kind = flags
        for b in prange((grad.size + block - 1) // block):
            lo = b * block
            hi = min(grad.size, lo + block)
            d = denom[lo:hi]
            _moments_one(grad[lo:hi], m[lo:hi], v[lo:hi], d, weight, beta2, value, tiny, flush,
                         raise_zeros)  # fmt: skip
            if kind:
                _correct_roots(d, kind == 2)
            else:
                _roots(d)
            _apply_one(d, m[lo:hi], lr[lo:hi], out[lo:hi], bias2_sqrt, eps, alpha, accumulate)

    _step_kernels = _jit(_step), spread(_step)


#: The square roots a one-pass step can take: MKL's SSE kernel's (the steps above), the
#: correctly rounded ones with the CPU's NaN for a negative (torch's where its ``sqrt`` is the
#: CPU's own instruction), or with MKL's +NaN for a negative (an MKL kernel that rounds
#: correctly); their codes in the compiled step.
MKL_SSE, CORRECT, CORRECT_MKL_NAN = "mkl-sse", "correct", "correct-mkl-nan"
ROOT_KINDS = (MKL_SSE, CORRECT, CORRECT_MKL_NAN)


def usable(kind: str = MKL_SSE) -> bool:
    """Whether the one-pass kernels of ``kind`` (:data:`ROOT_KINDS`) compile here: numba, and
    for MKL's kernel an x86-64 CPU (SSE's ``rsqrtps`` and ``sqrtps``, the latter as inline
    assembly)."""
    if kind != MKL_SSE:
        return AVAILABLE
    return AVAILABLE and platform.machine().lower() in ("x86_64", "amd64") and _ASSEMBLY


def roots(values: np.ndarray, kind: str = MKL_SSE) -> None:
    """The square roots of the 1-D contiguous float32 array ``values`` in place, as MKL's SSE
    kernel makes them (see the module docstring), or the correctly rounded ones (``kind``
    :data:`CORRECT` or :data:`CORRECT_MKL_NAN`); needs :func:`usable` of ``kind``."""
    if values.ndim != 1 or values.dtype != np.float32 or not values.flags.c_contiguous:
        raise ValueError(
            f"roots: a 1-D contiguous float32 array, not {values.dtype} {values.shape}"
        )
    if kind == MKL_SSE:
        _roots(values)
    else:
        _correct_roots(values, kind == CORRECT_MKL_NAN)


def step(
    state: tuple[Buffer, ...],
    betas: tuple[float, float],
    eps: float,
    bias2_sqrt: float,
    alpha: float,
    *,
    flush: bool,
    raise_zeros: bool,
    accumulate: bool,
    kind: str = MKL_SSE,
) -> None:
    """One Adam step over flat float32 CPU buffers ``state = (grad, m, v, denom, lr, out)``,
    block by block: :func:`~navbench.agents.common.adam_kernels.moments` (betas, ``flush``,
    ``raise_zeros`` to :data:`~navbench.agents.common.adam_kernels.TINY`), the square roots
    of ``kind``, then :func:`~navbench.agents.common.adam_kernels.apply` (``bias2_sqrt``,
    ``eps``, ``alpha``, ``accumulate``). Needs :func:`usable`; torch's numbers where
    :func:`root_kind` is ``kind``."""
    beta1, beta2 = betas
    scalars = (f32(1.0 - beta1), f32(beta2), f32(1.0 - beta2), f32(TINY), f32(bias2_sqrt),
               f32(eps), f32(alpha))  # fmt: skip
    arrays = tuple(as_array(t) for t in state)
    flags = (flush, raise_zeros, accumulate, ROOT_KINDS.index(kind))
    kernel_for_threads(_step_kernels)(*arrays, scalars, flags, BLOCK)


def reference_step(
    params: torch.Tensor,
    state: tuple[torch.Tensor, ...],
    count: int,
    flush: bool,
    kind: str = MKL_SSE,
) -> None:
    """:func:`~navbench.agents.common.adam_kernels.reference_step` as one pass (step
    ``count``, default betas and eps, the roots of ``kind``)."""
    grad, m, v, denom, lr = state
    bias2_sqrt, alpha = math.sqrt(1.0 - 0.999**count), -1.0 / (1.0 - 0.9**count)
    step((grad, m, v, denom, lr, params), (0.9, 0.999), 1e-8, bias2_sqrt, alpha, flush=flush,
         raise_zeros=True, accumulate=True, kind=kind)  # fmt: skip


def root_probe() -> torch.Tensor:
    """Floats whose roots decide :func:`roots_match_torch`: zeros, infinities, NaNs,
    negatives, every 64th float of [1, 4) (both exponent parities: the estimate's table), the
    floats about 0x7f7ff000 (where MKL's exact path starts), the smallest and largest
    subnormals, and 100 003 random bit patterns (about 400 000 floats, a few ms of roots)."""
    edges = [0.0, -0.0, float("inf"), float("-inf"), float("nan"), -float("nan"), -1.0, -1e-40]
    bits = [
        torch.arange(0x3F800000, 0x40800000, 64, dtype=torch.int64),  # [1, 4)
        torch.arange(0x7F7FE000, 0x7F800000, dtype=torch.int64),
        torch.arange(1, 1 << 12, dtype=torch.int64),
        torch.arange(0x007FF000, 0x00800800, dtype=torch.int64),
        torch.randint(0, 1 << 32, (100_003,), generator=torch.Generator().manual_seed(0)),
    ]
    every = torch.cat(bits).to(torch.int32).view(torch.float32)  # the low 32 bits' float
    return torch.cat([torch.tensor(edges), every])


def roots_match_torch(values: torch.Tensor | None = None, kind: str = MKL_SSE) -> bool:
    """Whether :func:`roots` of ``kind`` gives torch's ``sqrt`` bit for bit on ``values``
    (default :func:`root_probe`'s, whole and as a 7-float tensor and an odd-offset slice:
    torch's short and unaligned calls), NaNs' bits too."""
    if not usable(kind):
        return False
    values = root_probe() if values is None else values
    for part in (values, values[:7], values[3:1003]):
        got = part.clone()
        roots(got.numpy(), kind)
        if not torch.equal(got.view(torch.int32), torch.sqrt(part).view(torch.int32)):
            return False
    return True


def find_root_kind() -> str | None:
    """The kind of square root (:data:`ROOT_KINDS`) with which the one-pass step gives
    torch's operations' numbers bit for bit here, or None: the compiled passes match torch's
    (:func:`~navbench.agents.common.adam_kernels.matches_torch`), the roots equal torch's
    (:func:`roots_match_torch`; MKL's kernel only where torch has MKL), and
    :func:`~navbench.agents.common.adam_kernels.probe_run` of :func:`reference_step` over
    three blocks and a bit equals that of torch's operations."""
    if not adam_kernels.matches_torch():
        return None
    size, torchs = 3 * BLOCK + 5, None
    for kind in ROOT_KINDS:
        if kind == MKL_SSE and not torch.backends.mkl.is_available():
            continue
        if not roots_match_torch(kind=kind):
            continue
        if torchs is None:
            torchs = adam_kernels.probe_run(partial(adam_kernels.reference_step, False), size)
        mine = adam_kernels.probe_run(partial(reference_step, kind=kind), size)
        if adam_kernels.same_runs(mine, torchs):
            return kind
    return None


@cache
def root_kind() -> str | None:
    """:func:`find_root_kind`, once per process (about 20 ms with numba's cache warm)."""
    return find_root_kind()


def matches_torch() -> bool:
    """Whether a one-pass step gives torch's operations' numbers here (:func:`root_kind`)."""
    return root_kind() is not None
