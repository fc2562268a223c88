"""``navbench bench run``: one seed of a spec trained end to end, then Stable-Baselines3 doing
the same work, one after the other in one process.

navbench's side is :func:`navbench.training.run.train` on the spec with one seed, tracked into
a temporary local store: validations, MLflow logging and checkpoints included, as a user's run.
Stable-Baselines3's side (TD3 and DDPG specs) is its ``TD3`` / ``DDPG`` with the spec's
hyperparameters (its one learning rate: the actor's) on ``make_vec_env`` of the spec's world,
as many copies as the spec has robots per agent, learning for as many robot-steps as
navbench's run took, on one thread (its fastest setting here), with no validation or logging:
a comparison that favours SB3.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path
from typing import Any

#: The algorithms Stable-Baselines3 runs beside navbench (its class names).
SB3_ALGOS = {"td3": "TD3", "ddpg": "DDPG"}


def one_seed(spec: Any, seed: int, episodes: int | None, out: Path) -> Any:
    """``spec`` for a lone ``seed`` (and ``episodes`` per seed if given), tracked under ``out``."""
    train = {"seeds": [seed], **({"episodes": episodes} if episodes else {})}
    tracking = {"out": out, "tracking_uri": None}
    return spec.model_copy(
        update={
            "train": spec.train.model_copy(update=train),
            "tracking": spec.tracking.model_copy(update=tracking),
        }
    )


def time_navbench(spec: Any) -> dict[str, Any]:
    """Wall seconds of ``navbench train`` on ``spec`` (one seed), and the robot-steps it took."""
    from navbench.training.run import train

    start = time.perf_counter()
    outcome = train(spec)
    seconds = time.perf_counter() - start
    robot_steps = outcome.vector_steps * spec.train.robots_per_agent
    return {"seconds": seconds, "robot_steps": robot_steps, "episodes": outcome.episodes[0]}


def sb3_model(spec: Any, seed: int) -> Any:
    """Stable-Baselines3's model of ``spec``'s TD3 / DDPG agent on ``make_vec_env`` of its
    world (``spec.train.robots_per_agent`` copies)."""
    import numpy as np
    import stable_baselines3
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.noise import NormalActionNoise

    from navbench.envs import resolve

    config = spec.algo.agent_config()
    robots = spec.train.robots_per_agent
    env = make_vec_env(resolve(spec.env.name), robots, seed=seed, env_kwargs=spec.env.params())
    settings: dict[str, Any] = {}
    network: dict[str, Any] = {"net_arch": list(config.hidden)}
    if spec.algo.name == "td3":
        settings = {
            "policy_delay": config.policy_delay,
            "target_policy_noise": config.policy_noise,
            "target_noise_clip": config.noise_clip,
        }
        network["n_critics"] = config.n_critics
    act = env.action_space.shape
    model_class = getattr(stable_baselines3, SB3_ALGOS[spec.algo.name])
    return model_class(
        "MlpPolicy",
        env,
        learning_rate=config.actor_lr,
        buffer_size=config.buffer_size,
        learning_starts=config.learning_starts,
        batch_size=config.batch_size,
        tau=config.tau,
        gamma=config.gamma,
        train_freq=1,
        gradient_steps=config.updates_per_step,
        action_noise=NormalActionNoise(np.zeros(act), config.exploration_std * np.ones(act)),
        policy_kwargs=network,
        seed=seed,
        device="cpu",
        verbose=0,
        **settings,
    )


def time_sb3(spec: Any, seed: int, robot_steps: int) -> dict[str, Any]:
    """Wall seconds of Stable-Baselines3 learning ``robot_steps`` robot-steps of ``spec``'s
    agent (one thread), model construction included."""
    import torch

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        start = time.perf_counter()
        sb3_model(spec, seed).learn(total_timesteps=robot_steps)
        return {"seconds": time.perf_counter() - start, "robot_steps": robot_steps}
    finally:
        torch.set_num_threads(threads)


def bench_end_to_end(
    spec: Any, seed: int = 0, episodes: int | None = None, sb3: bool = True
) -> dict[str, Any]:
    """Both sides' wall seconds and robot-steps, ``speedup`` (SB3's seconds over navbench's,
    when SB3 ran), what was run and the machine (JSON-ready)."""
    from navbench.bench.machine import machine_info

    if seed < 0 or (episodes is not None and episodes < 1):
        raise ValueError(f"seed {seed} and episodes {episodes}: need seed >= 0, episodes >= 1")
    if spec.algo.name not in SB3_ALGOS:
        sb3 = False
    with tempfile.TemporaryDirectory(prefix="navbench-bench-run-") as folder:
        ours = time_navbench(one_seed(spec, seed, episodes, Path(folder)))
    result: dict[str, Any] = {
        "algo": spec.algo.name,
        "seed": seed,
        "episodes": ours["episodes"],
        "navbench": ours,
    }
    if sb3:
        theirs = time_sb3(spec, seed, ours["robot_steps"])
        result["sb3"] = theirs
        result["speedup"] = theirs["seconds"] / ours["seconds"]
    return {**result, "machine": machine_info()}
