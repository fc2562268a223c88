"""A layer's bias gradient, ``d`` summed over the batch, compiled with torch's sums.

torch's CPU ``sum`` over the middle axis of a packed ``(S, B, N)`` stack does not add the rows
in order: each column's rows go in blocks of 16 into a first accumulator, which is added into a
second after each block, the second into a third after each 16 blocks, and so on over four
levels (its "cascade sum", for accuracy), the levels added up at the end. :func:`column_sums`
runs that order, column by column, so it gives torch's numbers where torch takes this path: on
an AMD EPYC (Zen 5) for widths that are multiples of 32 (torch's blocks of four 8-float
vectors), every batch size tried; other widths add their last columns in another order.
:func:`matches_torch` checks a width and batch once per process; where it does not hold,
torch's ``sum`` is kept.
"""

from __future__ import annotations

from functools import cache

import numpy as np
import torch

from navbench.compiled import AVAILABLE, _jit, floats_at

#: torch's cascade: accumulator levels, and the least number of rows (as a power of two) a
#: level adds before passing its sum up.
LEVELS, MIN_LEVEL_POWER = 4, 4


def _column_sums(d, out, members, rows, cols):  # type: ignore[no-untyped-def]
    """``out[s, 0, j] = sum_i d[s, i, j]`` in torch's cascade order, for the packed float32
    ``(members, rows, cols)`` stack at address ``d`` into the packed ``(members, 1, cols)`` at
    ``out``."""
    src, dst, zero = floats_at(d), floats_at(out), np.float32(0.0)
    power = 0
    while (1 << power) < rows:
        power += 1
    power = max(MIN_LEVEL_POWER, power // LEVELS)
    mask = (1 << power) - 1
    acc = np.empty((LEVELS, cols), dtype=np.float32)
    for s in range(members):
        acc[:] = zero
        for i in range(rows):
            row = (s * rows + i) * cols
            for j in range(cols):
                acc[0, j] = acc[0, j] + src[row + j]
            done = i + 1
            if done & mask != 0:  # inside a block (a last, partial one is never passed up)
                continue
            for level in range(1, LEVELS):  # a block done: pass the sums up, level by level
                for j in range(cols):
                    acc[level, j] = acc[level, j] + acc[level - 1, j]
                    acc[level - 1, j] = zero
                if done & (mask << (level * power)) != 0:
                    break
        for level in range(1, LEVELS):
            for j in range(cols):
                acc[0, j] = acc[0, j] + acc[level, j]
        for j in range(cols):
            dst[s * cols + j] = acc[0, j]


if AVAILABLE:
    _column_sums = _jit(_column_sums)


def column_sums(d: torch.Tensor) -> torch.Tensor:
    """``d.sum(1, keepdim=True)`` by the compiled loop, for a packed float32 CPU ``(S, B, N)``
    stack (torch's numbers where :func:`matches_torch` says so)."""
    members, rows, cols = d.shape
    out = torch.empty(members, 1, cols, dtype=torch.float32, device="cpu")
    _column_sums(d.data_ptr(), out.data_ptr(), members, rows, cols)
    return out


@cache
def matches_torch(rows: int, cols: int) -> bool:
    """Whether :func:`column_sums` gives this machine's ``torch.sum`` bit for bit for batches
    of ``rows`` rows and ``cols`` columns (random floats, exact and signed zeros, stacks of 1
    and 3; once per process and shape)."""
    if not AVAILABLE or rows < 1 or cols < 1:
        return False
    generator = torch.Generator().manual_seed(rows * 1009 + cols)
    for members in (1, 3):
        d = torch.randn(members, rows, cols, generator=generator)
        d = d * torch.rand(members, rows, cols, generator=generator) ** 4 * 10
        d[:, ::5] = 0.0
        d[:, 1::7] = -0.0
        want = d.sum(1, keepdim=True)
        got = column_sums(d)
        if not torch.equal(got.view(torch.int32), want.view(torch.int32)):
            return False
    return True
