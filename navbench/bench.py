"""Throughput benchmarks (``navbench bench ...``): medians of repeated, timed runs.

Speed is measured here, never asserted in tests. Each measurement runs one untimed warm-up
repeat, then ``repeats`` timed ones, and reports the median.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable, Sequence
from typing import Any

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

        vector[str(n)] = _median_rate(run_vector, repeats)

    single_env = gym.make(resolve(env), n_obstacles=obstacles)
    single_env.reset(seed=seed)
    single_actions = rng.uniform(-1.0, 1.0, size=(1000, 2)).astype(np.float32)

    def run_single() -> int:
        for a in single_actions:
            _, _, terminated, truncated, _ = single_env.step(a)
            if terminated or truncated:
                single_env.reset()
        return len(single_actions)

    return {"vector": vector, "single": _median_rate(run_single, repeats)}


def bench_train(
    sizes: Sequence[int] = (1, 4, 8, 16),
    obstacles: int = 150,
    steps: int = 300,
    repeats: int = 3,
    include_sb3: bool = True,
    seed: int = 0,
) -> dict[str, object]:
    """Agent-steps per second of TD3 training with one gradient update per env step.

    Paper hyperparameters (2 x 128 networks, batch 32, a 100 000-transition buffer) except that
    learning starts after 256 transitions, so that every timed step includes an update; one
    robot per agent; ``obstacles`` cylinders; torch threads by
    :func:`~navbench.training.trainer.configure_torch_threads` (one for K < 4, all cores
    above) and one thread for Stable-Baselines3 (its fastest setting here). Returns
    ``{"navbench": {str(K): sps, ...}, "sb3_td3": sps}`` (or ``"sb3_skipped": why`` when SB3
    is not installed) where ``sps`` sums agent-steps over
    the population; Stable-Baselines3's TD3 uses the same networks, batch, buffer, noise and
    update schedule on the same env (``gymnasium.make("navbench/IndoorNav-v0")``).
    """
    import torch

    from navbench.agents import ALGOS
    from navbench.training.trainer import PopulationTrainer, configure_torch_threads

    warmup = 256
    config = ALGOS.get("td3").make_config(learning_starts=warmup)
    env_params = {"n_obstacles": obstacles}
    result: dict[str, object] = {}
    navbench: dict[str, float] = {}
    for k in sizes:
        configure_torch_threads(k)
        trainer = PopulationTrainer(
            [config] * k, [seed + i for i in range(k)], env_params, algo="td3"
        )
        for _ in range(warmup + 10):
            trainer.step()

        def run(trainer: PopulationTrainer = trainer, k: int = k) -> int:
            for _ in range(steps):
                trainer.step()
            return steps * k

        navbench[str(k)] = _median_rate(run, repeats)
    result["navbench"] = navbench
    if include_sb3 and not sb3_installed():
        result["sb3_skipped"] = SB3_MISSING
    elif include_sb3:
        torch.set_num_threads(1)
        result["sb3_td3"] = _bench_sb3_td3(obstacles, steps, repeats, warmup, seed)
    return result


#: Why the SB3 row is missing when stable-baselines3 is not installed.
SB3_MISSING = "stable-baselines3 is not installed (pip install stable-baselines3 adds its row)"


def sb3_installed() -> bool:
    """Whether Stable-Baselines3 can be imported (it is a dev extra, not a dependency)."""
    import importlib.util

    try:
        return importlib.util.find_spec("stable_baselines3") is not None
    except ValueError:  # present in sys.modules as None: an import would fail
        return False


def _bench_sb3_td3(obstacles: int, steps: int, repeats: int, warmup: int, seed: int) -> float:
    """Env-steps per second of Stable-Baselines3's TD3 learning on IndoorNav (see bench_train)."""
    import gymnasium as gym
    from stable_baselines3 import TD3
    from stable_baselines3.common.noise import NormalActionNoise

    from navbench.envs import ENV_ID

    env = gym.make(ENV_ID, n_obstacles=obstacles)
    model = TD3(
        "MlpPolicy",
        env,
        learning_rate=1e-4,
        buffer_size=100_000,
        learning_starts=warmup,
        batch_size=32,
        tau=0.005,
        gamma=0.99,
        train_freq=1,
        gradient_steps=1,
        action_noise=NormalActionNoise(np.zeros(2), 0.1 * np.ones(2)),
        policy_delay=2,
        target_policy_noise=0.2,
        target_noise_clip=0.5,
        policy_kwargs={"net_arch": [128, 128]},
        seed=seed,
        device="cpu",
        verbose=0,
    )
    model.learn(total_timesteps=warmup + 10)

    def run() -> int:
        model.learn(total_timesteps=steps, reset_num_timesteps=False)
        return steps

    return _median_rate(run, repeats)
