"""``navbench bench blas``: the compiled BLAS calls against torch's own products, in one process.

Two populations of the same agents and seeds step in alternate blocks of steps: one with every
product torch's (:func:`~navbench.agents.common.openblas_products.torch_products`), the other
on the compiled calls' library as this process chose it (OpenBLAS's AVX-512 kernels, or
torch's own MKL; ``NAVBENCH_BLAS`` picks). Alternating inside one process takes out most of
the drift a shared machine puts between two separate runs, which is larger than what the
library changes. The two train the same numbers, so their weights are compared bit for bit
at the end: a CPU on which the library would give other numbers shows it here.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Sequence
from typing import Any

import torch

#: The populations' blocks: each times this many steps, the two taking turns.
BLOCK_STEPS = 100


def bench_blas(
    sizes: Sequence[int] = (1, 8, 16),
    algos: Sequence[str] = ("td3",),
    blocks: int = 12,
    obstacles: int = 150,
    seed: int = 0,
) -> dict[str, Any]:
    """Milliseconds per training step on torch's products and on the library, for each
    algorithm and population size K: ``{"library": what the calls use, "rows": {algo: {str(K):
    {"torch_ms", "library_ms" (medians of ``blocks`` blocks of :data:`BLOCK_STEPS` steps),
    "speedup" (median of the blocks' paired ratios), "same_weights" (bit for bit at the
    end)}}}, "machine": ...}``; ``"library"`` is ``"torch"`` (and no rows) where no compiled
    calls run here."""
    from navbench.agents.common.openblas_products import kernels
    from navbench.bench.machine import machine_info

    result: dict[str, Any] = {"library": kernels(), "rows": {}, "machine": machine_info()}
    if result["library"] == "torch":
        return result
    for algo in algos:
        result["rows"][algo] = {str(k): _compare(algo, k, blocks, obstacles, seed) for k in sizes}
    return result


def _compare(algo: str, agents: int, blocks: int, obstacles: int, seed: int) -> dict[str, Any]:
    """One population size's figures (see :func:`bench_blas`)."""
    from navbench.agents.common.openblas_products import torch_products
    from navbench.bench.train import _trainer

    with torch_products():
        on_torch = _trainer(algo, agents, obstacles, seed)
    on_library = _trainer(algo, agents, obstacles, seed)
    times: dict[str, list[float]] = {"torch": [], "library": []}
    for block in range(blocks):
        order = ("torch", "library") if block % 2 == 0 else ("library", "torch")
        for side in order:
            if side == "torch":
                with torch_products():
                    times[side].append(_block_ms(on_torch))
            else:
                times[side].append(_block_ms(on_library))
    paired = [t / lib for t, lib in zip(times["torch"], times["library"], strict=True)]
    return {
        "torch_ms": statistics.median(times["torch"]),
        "library_ms": statistics.median(times["library"]),
        "speedup": statistics.median(paired),
        "same_weights": _same_weights(on_torch.population, on_library.population),
    }


def _block_ms(trainer: Any) -> float:
    """Milliseconds per step over :data:`BLOCK_STEPS` steps of ``trainer``."""
    start = time.perf_counter()
    for _ in range(BLOCK_STEPS):
        trainer.step()
    return 1e3 * (time.perf_counter() - start) / BLOCK_STEPS


def _same_weights(a: Any, b: Any) -> bool:
    """Whether two populations' states hold the same tensors, bit for bit."""

    def tensors(state: Any) -> list[torch.Tensor]:
        if isinstance(state, torch.Tensor):
            return [state]
        if isinstance(state, dict):
            return [t for key in sorted(state) for t in tensors(state[key])]
        if isinstance(state, list | tuple):
            return [t for item in state for t in tensors(item)]
        return []

    left, right = tensors(a.state_dict()), tensors(b.state_dict())
    return len(left) == len(right) > 0 and all(
        x.shape == y.shape and torch.equal(_bytes(x), _bytes(y))
        for x, y in zip(left, right, strict=True)
    )


def _bytes(t: torch.Tensor) -> torch.Tensor:
    """``t``'s bytes (floats compared by their bits: NaNs and signed zeros too)."""
    return t.detach().contiguous().reshape(-1).view(torch.uint8)
