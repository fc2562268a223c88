"""Adam's elementwise passes fused into two compiled loops, with torch's rounding.

:class:`~navbench.agents.common.adam.StackedAdam` written as torch operations makes ten passes
over buffers as long as all the parameters; from K = 8 agents those passes were the largest
single item of a training step. Here a step is three passes: :func:`moments` (the subnormal
flush, the first and second moments and the clamp before the square root, in one loop),
torch's own ``sqrt_`` (kept here: torch's CPU square root is not the correctly rounded one on
every build; on an AMD EPYC Zen 5 with AVX-512, torch 2.13's ``sqrt_`` put 20 % of 200 000
random floats one ulp from the correctly rounded root. Where that root is MKL's SSE kernel,
:mod:`~navbench.agents.common.adam_one_pass` reproduces it and makes the three passes one),
and :func:`apply` (bias corrections, the ratio, the per-member
learning rate and the weight update, in one loop).

Each element gets the operations torch's CPU kernels do, in their order and with their
rounding: ``lerp_`` with a weight under 0.5 is ``fma(w, end - self, self)``, ``addcmul_`` is
``fma(value * t1, t2, self)``, ``add_(x, alpha)`` is ``fma(x, alpha, self)``; scalars are
rounded to float32 first, as torch does for a float32 tensor. Whether this machine's torch
rounds that way is checked once per process on a probe (:func:`matches_torch`); where it does
not (another build, another CPU), :class:`StackedAdam` keeps its torch operations. Elementwise,
so member ``m``'s numbers never depend on the other members or on where its slice starts, nor
on how many threads share the loop. The loops run on as many of numba's threads as torch has
(the count a run's thread choice sets; numba's OpenMP pool is torch's; each build cached
apart by :func:`navbench.compiled.spread`): on an AMD EPYC Zen 5, a TD3 K = 8 step on two
threads took 1.68-1.72 ms with the loops on both threads against 1.87-2.00 ms with them on
one (954cf94 against 9a0050c, five alternations). Until then the loops ran on one thread:
the commit that wrote them (304c9b1, on a Zen 2) found numba's threads beside torch's slower
at K = 8. The thread choice times whole steps, so where that holds it keeps one thread for
both.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import cache, partial
from typing import Any

import numpy as np
import torch

from navbench.compiled import AVAILABLE, _jit, prange, set_threads, spread

if AVAILABLE:
    from numba import types
    from numba.extending import intrinsic

    @intrinsic
    def _fma(typingctx: Any, a: Any, b: Any, c: Any) -> Any:
        """``a * b + c`` rounded once (float32): the fused multiply-add torch's kernels use."""
        sig = types.float32(types.float32, types.float32, types.float32)

        def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
            return builder.fma(*args)

        return sig, codegen

    def _moments(grad, m, v, denom, weight, beta2, value, tiny, flush, raise_zeros):  # type: ignore[no-untyped-def]
        zero = np.float32(0.0)
        for i in prange(grad.size):
            mi, vi, g = m[i], v[i], grad[i]
            if flush:  # masked_fill_(abs() < tiny, 0)
                if abs(mi) < tiny:
                    mi = zero
                if abs(vi) < tiny:
                    vi = zero
            mi = _fma(weight, g - mi, mi)  # m.lerp_(g, weight)
            vi = _fma(value * g, g, vi * beta2)  # v.mul_(beta2).addcmul_(g, g, value)
            m[i], v[i] = mi, vi
            denom[i] = tiny if raise_zeros and vi < tiny else vi  # clamp_min (NaN stays NaN)

    def _apply(denom, m, lr, out, bias2_sqrt, eps, alpha, accumulate):  # type: ignore[no-untyped-def]
        for i in prange(out.size):
            ratio = (m[i] / (denom[i] / bias2_sqrt + eps)) * lr[i]
            out[i] = _fma(ratio, alpha, out[i]) if accumulate else ratio

    # compiled twice: one thread (prange is range there), and spread over numba's threads
    _moments_kernels = _jit(_moments), spread(_moments)
    _apply_kernels = _jit(_apply), spread(_apply)


#: The smallest normal float32: Adam's zero second moments are raised to it before the root.
TINY = float(torch.finfo(torch.float32).tiny)


def kernel_for_threads(kernels: tuple[Any, Any]) -> Any:
    """The one-thread kernel of ``kernels`` where torch has one thread, else the spread one
    with numba's thread count set to torch's."""
    threads = torch.get_num_threads()
    if threads == 1:
        return kernels[0]
    set_threads(threads)
    return kernels[1]


def f32(x: float) -> np.float32:
    """``x`` rounded to float32 (as torch rounds a scalar for a float32 tensor)."""
    return np.float32(x)


#: A flat float32 CPU buffer: a tensor, or the numpy view of one (made once by a caller that
#: steps often: a tensor's ``.numpy()`` costs about half a microsecond a call).
Buffer = torch.Tensor | np.ndarray


def as_array(buffer: Buffer) -> np.ndarray:
    """``buffer`` as a numpy array (a tensor's view; an array as it is)."""
    return buffer if isinstance(buffer, np.ndarray) else buffer.numpy()


def moments(
    grad: Buffer,
    m: Buffer,
    v: Buffer,
    denom: Buffer,
    betas: tuple[float, float],
    tiny: float,
    flush: bool,
    raise_zeros: bool,
) -> None:
    """Update the moments ``m``, ``v`` in place from ``grad`` (after flushing moments below
    ``tiny`` to zero when ``flush``) and write ``v`` (raised to ``tiny`` when ``raise_zeros``)
    into ``denom``, ready for its square root. All flat float32 CPU buffers of one length."""
    beta1, beta2 = betas
    arrays = (as_array(t) for t in (grad, m, v, denom))
    scalars = (f32(1.0 - beta1), f32(beta2), f32(1.0 - beta2), f32(tiny))
    kernel_for_threads(_moments_kernels)(*arrays, *scalars, flush, raise_zeros)


def apply(
    denom: Buffer,
    m: Buffer,
    lr: Buffer,
    out: Buffer,
    bias2_sqrt: float,
    eps: float,
    alpha: float,
    accumulate: bool,
) -> None:
    """With ``denom`` holding ``sqrt(v)``: ``out += alpha * lr * m / (denom / bias2_sqrt +
    eps)`` when ``accumulate`` (``out``: the flat parameters), else ``out = lr * m / (...)``.
    Flat float32 CPU buffers of one length."""
    arrays = (as_array(t) for t in (denom, m, lr, out))
    kernel_for_threads(_apply_kernels)(*arrays, f32(bias2_sqrt), f32(eps), f32(alpha), accumulate)


def torch_moments(
    grad: torch.Tensor,
    m: torch.Tensor,
    v: torch.Tensor,
    denom: torch.Tensor,
    betas: tuple[float, float],
    tiny: float,
    flush: bool,
    raise_zeros: bool,
) -> None:
    """:func:`moments` as the torch operations it stands for (the reference, and the path on
    other devices or where :func:`matches_torch` is False)."""
    beta1, beta2 = betas
    if flush:
        for moment in (m, v):
            moment.masked_fill_(moment.abs() < tiny, 0.0)
    m.lerp_(grad, 1.0 - beta1)
    v.mul_(beta2).addcmul_(grad, grad, value=1.0 - beta2)
    if raise_zeros:
        torch.clamp_min(v, tiny, out=denom)
    else:
        denom.copy_(v)


def torch_apply(
    denom: torch.Tensor,
    m: torch.Tensor,
    lr: torch.Tensor,
    out: torch.Tensor,
    bias2_sqrt: float,
    eps: float,
    alpha: float,
    accumulate: bool,
) -> None:
    """:func:`apply` as the torch operations it stands for (``denom`` is used as scratch)."""
    denom.div_(bias2_sqrt).add_(eps)
    ratio = torch.div(m, denom, out=denom).mul_(lr)
    if accumulate:
        out.add_(ratio, alpha=alpha)
    else:
        out.copy_(ratio)


def reference_step(
    fused: bool, params: torch.Tensor, state: tuple[torch.Tensor, ...], step: int, flush: bool
) -> None:
    """One Adam step (default betas and eps) of flat ``params`` with ``state = (grad, m, v,
    denom, lr)``, through the compiled passes (``fused``) or the torch operations."""
    grad, m, v, denom, lr = state
    first, second = (moments, apply) if fused else (torch_moments, torch_apply)
    first(grad, m, v, denom, (0.9, 0.999), TINY, flush, True)
    denom.sqrt_()
    bias2_sqrt = math.sqrt(1.0 - 0.999**step)
    second(denom, m, lr, params, bias2_sqrt, 1e-8, -1.0 / (1.0 - 0.9**step), True)


#: A reference step: ``(params, state, step, flush)`` as :func:`reference_step` takes them.
ReferenceStep = Callable[[torch.Tensor, tuple[torch.Tensor, ...], int, bool], None]


def probe_run(take_step: ReferenceStep, size: int = 4_099) -> tuple[torch.Tensor, ...]:
    """Weights and moments ``(params, m, v)`` after four steps of ``take_step`` on a probe of
    ``size`` floats (random values, zeros, subnormal moments, a flush, two learning rates),
    the same start every call: two step functions give torch's numbers alike where their
    results are equal."""
    generator = torch.Generator().manual_seed(0)
    params = torch.randn(size, generator=generator) * 0.1
    lr = torch.full((size,), 1e-3)
    lr[size // 3 :] = 3e-4
    grad, m, v, denom = (torch.zeros(size) for _ in range(4))
    draws = torch.Generator().manual_seed(1)
    for step in range(1, 5):
        grad.copy_(torch.randn(size, generator=draws) * 1e-2)
        grad[:97], grad[97:131] = 0.0, 1e-37  # ReLUs that never fire; subnormal moments
        take_step(params, (grad, m, v, denom, lr), step, step == 3)
    return params, m, v


def same_runs(a: tuple[torch.Tensor, ...], b: tuple[torch.Tensor, ...]) -> bool:
    """Whether two :func:`probe_run` results are equal bit for bit."""
    return all(
        torch.equal(x.view(torch.int32), y.view(torch.int32)) for x, y in zip(a, b, strict=True)
    )


@cache
def matches_torch() -> bool:
    """Whether the compiled passes give torch's operations' numbers bit for bit on this
    machine: :func:`probe_run` of both, its length not a multiple of any vector width
    (about 10 ms, once)."""
    if not AVAILABLE:
        return False
    return same_runs(
        probe_run(partial(reference_step, True)), probe_run(partial(reference_step, False))
    )
