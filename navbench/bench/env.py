"""``navbench bench env``: robot-steps per second of a registered world."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from navbench.bench.timing import median_rate

#: Robot-steps per timed repeat of the vector-env benchmark (fewer steps for larger N).
ENV_ROBOT_STEPS = 60_000


#: The map world's row of the benchmark: the Willow Garage office at N = 1024.
MAP_WORLD, MAP, MAP_SIZES = "navbench/IndoorNavMap-v0", "willow", (1024,)


def bench_env(
    sizes: Sequence[int] = (1, 64, 1024),
    obstacles: int = 200,
    repeats: int = 5,
    seed: int = 0,
    env: str = "navbench/IndoorNav-v0",
    map_sizes: Sequence[int] = MAP_SIZES,
) -> dict[str, object]:
    """Robot-steps per second of ``env`` (a registered world: IndoorNav-v0 by default) at
    ``obstacles`` cylinders, and of the map world on the Willow office, uniform random actions.

    Returns ``{"vector": {str(N): sps, ...}, "single": sps, "map": {str(N): sps, ...}}``: the
    native vector env (default next-step autoreset, so resets are part of the cost) for each
    N, the single ``gymnasium.make`` env (with gymnasium's default wrappers, reset by hand on
    episode end), and the map world's vector env for each N of ``map_sizes`` (none: no
    ``"map"``), timed in the same run, and ``"machine"``: what they ran on
    (:func:`~navbench.bench.machine.machine_info`).
    """
    import gymnasium as gym

    from navbench.bench.machine import machine_info
    from navbench.envs import resolve

    rng = np.random.default_rng(seed)
    vector = {
        str(n): _vector_rate(env, n, {"n_obstacles": obstacles}, rng, repeats, seed) for n in sizes
    }
    on_map = {
        str(n): _vector_rate(MAP_WORLD, n, {"map": MAP}, rng, repeats, seed) for n in map_sizes
    }

    single_env = gym.make(resolve(env), n_obstacles=obstacles)
    single_env.reset(seed=seed)
    single_actions = rng.uniform(-1.0, 1.0, size=(1000, 2)).astype(np.float32)

    def run_single() -> int:
        for a in single_actions:
            _, _, terminated, truncated, _ = single_env.step(a)
            if terminated or truncated:
                single_env.reset()
        return len(single_actions)

    result: dict[str, object] = {"vector": vector, "single": median_rate(run_single, repeats)}
    if on_map:
        result["map"] = on_map
    return {**result, "machine": machine_info()}


def _vector_rate(
    env: str,
    n: int,
    params: dict[str, Any],
    rng: np.random.Generator,
    repeats: int,
    seed: int,
) -> float:
    """Median robot-steps per second of ``env``'s vector env of ``n`` robots with ``params``."""
    from navbench.envs import make

    vec = make(env, num_envs=n, **params)
    vec.reset(seed=seed)
    steps = int(np.clip(ENV_ROBOT_STEPS // n, 60, 1000))
    actions = rng.uniform(-1.0, 1.0, size=(steps, n, 2)).astype(np.float32)

    def run_vector() -> int:
        for a in actions:
            vec.step(a)
        return actions.shape[0] * actions.shape[1]

    return median_rate(run_vector, repeats)
