"""The random streams of IndoorNav robots: each robot's scenario and noise generators, and the
fault and sensor-noise numbers drawn from them a block of steps at a time."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from navbench.envs.pcg64_rows import uniform_rows

#: Steps of fault and sensor-noise random numbers drawn per call to a robot's generator.
DRAW_BLOCK = 64

IntArray = NDArray[np.int64]
FloatArray = NDArray[np.float64]


def make_generators(seed: int | None) -> tuple[np.random.Generator, np.random.Generator, int]:
    """The (scenario, noise) generators of a robot seeded with ``seed`` (fresh entropy if None),
    and the integer seed actually used."""
    if seed is None:
        seed = int(np.random.SeedSequence().generate_state(1, dtype=np.uint64)[0] >> 1)
    sequence = np.random.SeedSequence(seed)
    scenario = np.random.Generator(np.random.PCG64(sequence))
    noise = np.random.Generator(np.random.PCG64(sequence.spawn(1)[0]))
    return scenario, noise, int(seed)


class BlockDraws:
    """Per-robot random rows drawn ``DRAW_BLOCK`` at a time from each robot's own generator,
    so that N robots cost N/``DRAW_BLOCK`` generator calls per step instead of N."""

    def __init__(self, num_robots: int, width: int, normal: bool) -> None:
        self.normal = normal
        self.buffer = np.zeros((num_robots, DRAW_BLOCK, width))
        self.cursor = np.full(num_robots, DRAW_BLOCK, dtype=np.int64)

    def restart(self, robots: IntArray) -> None:
        self.cursor[robots] = DRAW_BLOCK

    def take(self, robots: IntArray, rngs: Sequence[np.random.Generator]) -> FloatArray:
        shape = self.buffer.shape[1:]
        empty = robots[self.cursor[robots] >= DRAW_BLOCK]
        if self.normal:
            for r in empty:
                self.buffer[r] = rngs[r].standard_normal(shape)
        elif empty.size:  # rng.random(shape) of each, in one call
            rows = uniform_rows([rngs[r] for r in empty], math.prod(shape), len(self.cursor))
            self.buffer[empty] = rows.reshape(len(empty), *shape)
        self.cursor[empty] = 0
        rows = self.buffer[robots, self.cursor[robots]]
        self.cursor[robots] += 1
        return rows


def generators_from_states(states: Sequence[dict[str, Any]]) -> list[np.random.Generator]:
    """Generators restored from their ``bit_generator.state`` dicts (as a checkpoint holds them)."""
    out = []
    for s in states:
        g = np.random.Generator(np.random.PCG64())
        g.bit_generator.state = s
        out.append(g)
    return out
