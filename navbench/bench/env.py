"""``navbench bench env``: robot-steps per second of a registered world."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from navbench.bench.timing import median_rate

#: Robot-steps per timed repeat of the vector-env benchmark (fewer steps for larger N).
ENV_ROBOT_STEPS = 60_000


def bench_env(
    sizes: Sequence[int] = (1, 64, 1024),
    obstacles: int = 200,
    repeats: int = 5,
    seed: int = 0,
    env: str = "navbench/IndoorNav-v0",
) -> dict[str, object]:
    """Robot-steps per second of ``env`` (a registered world: IndoorNav-v0 by default) at
    ``obstacles`` cylinders, uniform random actions.

    Returns ``{"vector": {str(N): sps, ...}, "single": sps}``: the native vector env (default
    next-step autoreset, so resets are part of the cost) for each N, and the single
    ``gymnasium.make("navbench/IndoorNav-v0")`` env (with gymnasium's default wrappers, reset
    by hand on episode end).
    """
    import gymnasium as gym

    from navbench.envs import make, resolve

    rng = np.random.default_rng(seed)
    vector: dict[str, float] = {}
    for n in sizes:
        vec = make(env, num_envs=n, n_obstacles=obstacles)
        vec.reset(seed=seed)
        steps = int(np.clip(ENV_ROBOT_STEPS // n, 60, 1000))
        actions = rng.uniform(-1.0, 1.0, size=(steps, n, 2)).astype(np.float32)

        def run_vector(vec: Any = vec, actions: np.ndarray = actions) -> int:
            for a in actions:
                vec.step(a)
            return actions.shape[0] * actions.shape[1]

        vector[str(n)] = median_rate(run_vector, repeats)

    single_env = gym.make(resolve(env), n_obstacles=obstacles)
    single_env.reset(seed=seed)
    single_actions = rng.uniform(-1.0, 1.0, size=(1000, 2)).astype(np.float32)

    def run_single() -> int:
        for a in single_actions:
            _, _, terminated, truncated, _ = single_env.step(a)
            if terminated or truncated:
                single_env.reset()
        return len(single_actions)

    return {"vector": vector, "single": median_rate(run_single, repeats)}
