"""The matrix-product floor of a training step: the time its matrix products alone take.

A step's matrix products (every ``bmm``, ``baddbmm``, ``mm`` and ``addmm`` the population runs:
acting, targets, forward and backward passes) are recorded once with their shapes and memory
layouts, then replayed back to back on fresh tensors of the same layouts and timed. The
products are a step's unavoidable arithmetic, so ``agents / floor_seconds`` estimates the
fastest a population could train on the machine at hand (an estimate: fresh random inputs, a
warm cache), and a measured rate divided by it says how much of a step is that arithmetic.
Products that run on the compiled calls' library (OpenBLAS's AVX-512 kernels where torch's
MKL runs AVX2, else torch's MKL itself: :mod:`~navbench.agents.common.openblas_products`) are
recorded there and replayed the same way, so the floor is the products' cost on the kernels a step
uses. Products navbench computes otherwise are not in it: a one- or two-column last layer (a
compiled loop, :mod:`navbench.agents.common.one_column`) and a one-column input gradient (a
broadcast product, :mod:`navbench.agents.common.narrow_grads`), under 1 % of the step's
multiply-adds.
"""

from __future__ import annotations

import math
import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import torch
from torch.utils._python_dispatch import TorchDispatchMode

from navbench.agents.common import openblas_products

_MATMULS = {
    torch.ops.aten.bmm.default,
    torch.ops.aten.baddbmm.default,
    torch.ops.aten.mm.default,
    torch.ops.aten.addmm.default,
    torch.ops.aten.bmm.out,
    torch.ops.aten.baddbmm.out,
    torch.ops.aten.mm.out,
    torch.ops.aten.addmm.out,
}


@dataclass(frozen=True)
class Product:
    """One recorded matrix product: the operator and each tensor argument's shape and strides
    (other arguments kept as they were)."""

    op: Any
    layouts: tuple[tuple[tuple[int, ...], tuple[int, ...]] | None, ...]
    others: tuple[Any, ...]
    kwargs: dict[str, Any]

    @property
    def flops(self) -> int:
        """Floating-point operations (2 per multiply-add) of the product."""
        shapes = [layout[0] for layout in self.layouts if layout is not None]
        a, b = shapes[-2], shapes[-1]
        batch = a[0] if len(a) == 3 else 1
        return 2 * batch * a[-2] * a[-1] * b[-1]


class _Recorder(TorchDispatchMode):
    def __init__(self) -> None:
        super().__init__()
        self.products: list[Product] = []

    def __torch_dispatch__(self, func, types, args=(), kwargs=None):  # type: ignore[no-untyped-def]
        kwargs = kwargs or {}
        if func in _MATMULS and not openblas_products.probing():
            layouts = tuple(
                (tuple(a.shape), tuple(a.stride())) if isinstance(a, torch.Tensor) else None
                for a in args
            )
            others = tuple(None if isinstance(a, torch.Tensor) else a for a in args)
            plain = {k: v for k, v in kwargs.items() if not isinstance(v, torch.Tensor)}
            self.products.append(Product(func.overloadpacket.default, layouts, others, plain))
        return func(*args, **kwargs)


def record_products(step: Callable[[], object]) -> list[Product]:
    """The matrix products one call of ``step`` runs: torch's in order, then those run on
    OpenBLAS (:mod:`~navbench.agents.common.openblas_products`) in order."""
    with openblas_products.recording() as on_openblas, _Recorder() as recorder:
        step()
    replayed = [
        Product(openblas_products.replay, layouts, (None,) * 4, {}) for layouts in on_openblas
    ]
    return recorder.products + replayed


def _replay_args(product: Product) -> tuple[Any, ...]:
    args = []
    for layout, other in zip(product.layouts, product.others, strict=True):
        if layout is None:
            args.append(other)
            continue
        shape, stride = layout
        extent = 1 + sum((n - 1) * s for n, s in zip(shape, stride, strict=True) if n > 0)
        storage = torch.randn(max(extent, 1))
        args.append(storage.as_strided(shape, stride))
    return tuple(args)


def time_products(products: list[Product], repeats: int = 20) -> float:
    """Median seconds of running ``products`` once each, back to back (fresh random inputs of
    the recorded layouts; one untimed warm-up)."""
    calls = [(p.op, _replay_args(p), p.kwargs) for p in products]

    def run() -> None:
        for op, args, kwargs in calls:
            op(*args, **kwargs)

    run()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        run()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def step_floor(step: Callable[[], object], agents: int, repeats: int = 20) -> dict[str, float]:
    """The floor of a training step of ``agents`` agents: ``{"agent_steps_per_s": ...,
    "matmul_gflops": ...}``, the agent-steps per second if a step cost only its matrix
    products, and the rate (GFLOP/s) those products ran at."""
    products = record_products(step)
    if not products:
        return {"agent_steps_per_s": math.inf, "matmul_gflops": 0.0}
    seconds = time_products(products, repeats)
    flops = sum(p.flops for p in products)
    return {"agent_steps_per_s": agents / seconds, "matmul_gflops": flops / seconds / 1e9}
