"""Stable-Baselines3's TD3 on IndoorNav, the outside reference of ``navbench bench train``."""

from __future__ import annotations

import numpy as np

from navbench.bench.timing import median_rate

#: Why the SB3 row is missing when stable-baselines3 is not installed.
SB3_MISSING = "stable-baselines3 is not installed (pip install stable-baselines3 adds its row)"


def sb3_installed() -> bool:
    """Whether Stable-Baselines3 can be imported (it is a dev extra, not a dependency)."""
    import importlib.util

    try:
        return importlib.util.find_spec("stable_baselines3") is not None
    except ValueError:  # present in sys.modules as None: an import would fail
        return False


def bench_sb3_td3(obstacles: int, steps: int, repeats: int, warmup: int, seed: int) -> float:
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

    return median_rate(run, repeats)
