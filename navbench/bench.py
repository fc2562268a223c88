"""Throughput benchmarks (``navbench bench ...``): medians of repeated, timed runs.

Speed is measured here, never asserted in tests. Each measurement runs one untimed warm-up
repeat, then ``repeats`` timed ones, and reports the median.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable, Sequence

import numpy as np

#: Robot-steps per timed repeat of the vector-env benchmark (fewer steps for larger N).
ENV_ROBOT_STEPS = 60_000


def _median_rate(run: Callable[[], int], repeats: int) -> float:
    """Median of ``work / seconds`` over ``repeats`` timed calls of ``run`` (after a warm-up)."""
    run()
    rates = []
    for _ in range(repeats):
        start = time.perf_counter()
        work = run()
        rates.append(work / (time.perf_counter() - start))
    return statistics.median(rates)


def bench_env(
    sizes: Sequence[int] = (1, 64, 1024),
    obstacles: int = 200,
    repeats: int = 5,
    seed: int = 0,
) -> dict[str, object]:
    """Robot-steps per second of IndoorNav at ``obstacles`` cylinders, uniform random actions.

    Returns ``{"vector": {str(N): sps, ...}, "single": sps}``: the native vector env (default
    next-step autoreset, so resets are part of the cost) for each N, and the single
    ``gymnasium.make("navbench/IndoorNav-v0")`` env (with gymnasium's default wrappers, reset
    by hand on episode end).
    """
    import gymnasium as gym

    from navbench.envs import ENV_ID, IndoorNavVectorEnv

    rng = np.random.default_rng(seed)
    vector: dict[str, float] = {}
    for n in sizes:
        env = IndoorNavVectorEnv(num_envs=n, n_obstacles=obstacles)
        env.reset(seed=seed)
        steps = int(np.clip(ENV_ROBOT_STEPS // n, 60, 1000))
        actions = rng.uniform(-1.0, 1.0, size=(steps, n, 2)).astype(np.float32)

        def run_vector(env: IndoorNavVectorEnv = env, actions: np.ndarray = actions) -> int:
            for a in actions:
                env.step(a)
            return actions.shape[0] * actions.shape[1]

        vector[str(n)] = _median_rate(run_vector, repeats)

    single_env = gym.make(ENV_ID, n_obstacles=obstacles)
    single_env.reset(seed=seed)
    single_actions = rng.uniform(-1.0, 1.0, size=(1000, 2)).astype(np.float32)

    def run_single() -> int:
        for a in single_actions:
            _, _, terminated, truncated, _ = single_env.step(a)
            if terminated or truncated:
                single_env.reset()
        return len(single_actions)

    return {"vector": vector, "single": _median_rate(run_single, repeats)}
