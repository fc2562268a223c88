"""``navbench bench run``: one seed of a spec trained end to end, then Stable-Baselines3 doing
the same work, one after the other in one process.

navbench's side is :func:`navbench.training.run.train` on the spec with one seed, tracked into
a temporary local store: validations, MLflow logging and checkpoints included, as a user's run.
Stable-Baselines3's side (TD3 and DDPG specs) is its ``TD3`` / ``DDPG`` with the spec's
hyperparameters (its one learning rate: the actor's) on ``make_vec_env`` of the spec's world,
as many copies as the spec has robots per agent, learning for as many robot-steps as
navbench's run took, on one thread (its fastest setting here), with no validation or logging:
a comparison that favours SB3. ``--repeats`` runs the two sides in pairs, the order turned
around each pair, and reports the medians: on a shared machine one pair's ratio moves with the
hour.
"""

from __future__ import annotations

import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from statistics import median
from typing import Any


class UnequalRunsError(RuntimeError):
    """navbench's repeated runs of one spec and seed took different robot-steps."""


#: The algorithms Stable-Baselines3 runs beside navbench (its class names).
SB3_ALGOS = {"td3": "TD3", "ddpg": "DDPG"}


def one_seed(spec: Any, seed: int, episodes: int | None, out: Path) -> Any:
    """``spec`` for a lone ``seed`` (and ``episodes`` per seed if given), tracked under ``out``."""
    train = {"seeds": [seed], **({"episodes": episodes} if episodes else {})}
    one = spec.model_copy(update={"train": spec.train.model_copy(update=train)})
    return one.with_tracking(out=out, tracking_uri=None)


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


def timed_pairs(
    spec: Any,
    seed: int,
    episodes: int | None,
    sb3: bool,
    repeats: int,
    said: Callable[[str], None] | None = None,
) -> list[dict[str, Any]]:
    """``repeats`` pairs of navbench's run and (with ``sb3``) SB3's on as many robot-steps:
    navbench first in even pairs, SB3 first in odd ones (on the first pair's robot-steps: the
    training is deterministic). Each pair is ``{"first", "navbench", "sb3", "speedup"}`` (the
    last two with ``sb3``); ``said`` is told what starts."""
    pairs: list[dict[str, Any]] = []
    steps = 0
    for index in range(repeats):
        pair: dict[str, Any] = {"first": "sb3" if sb3 and index % 2 else "navbench"}
        order = ["navbench", "sb3"] if sb3 else ["navbench"]
        for side in order if pair["first"] == "navbench" else order[::-1]:
            if said is not None:
                said(f"pair {index + 1} of {repeats}: {side}")
            if side == "sb3":
                pair["sb3"] = time_sb3(spec, seed, steps)
                continue
            with tempfile.TemporaryDirectory(prefix="navbench-bench-run-") as folder:
                pair["navbench"] = time_navbench(one_seed(spec, seed, episodes, Path(folder)))
            ran = pair["navbench"]["robot_steps"]
            if steps and ran != steps:  # SB3's runs would not do the same work
                raise UnequalRunsError(
                    f"navbench's runs took {steps} and {ran} robot-steps: its training is not "
                    "deterministic on this machine, so the pairs would not do the same work"
                )
            steps = ran
        if sb3:
            pair["speedup"] = pair["sb3"]["seconds"] / pair["navbench"]["seconds"]
        pairs.append(pair)
    return pairs


def bench_end_to_end(
    spec: Any,
    seed: int = 0,
    episodes: int | None = None,
    sb3: bool = True,
    repeats: int = 1,
    said: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Both sides' wall seconds and robot-steps, ``speedup`` (SB3's seconds over navbench's,
    when SB3 ran), ``pairs`` (each repeat's seconds and ratio), what was run and the machine
    (JSON-ready).

    With ``repeats`` > 1 the sides run that many times in pairs, the order turned around each
    pair (:func:`timed_pairs`), so that a machine drifting one way during the runs favours
    neither side: each side's ``seconds`` is then the median of its runs and ``speedup`` the
    median of the pairs' ratios. ``said`` is told what starts (one line)."""
    from navbench.bench.machine import machine_info

    if seed < 0 or (episodes is not None and episodes < 1) or repeats < 1:
        raise ValueError(
            f"seed {seed}, episodes {episodes}, repeats {repeats}: need seed >= 0, "
            "episodes >= 1, repeats >= 1"
        )
    if spec.algo.name not in SB3_ALGOS:
        sb3 = False
    pairs = timed_pairs(spec, seed, episodes, sb3, repeats, said)
    ours = {**pairs[0]["navbench"], "seconds": median(p["navbench"]["seconds"] for p in pairs)}
    result: dict[str, Any] = {
        "algo": spec.algo.name,
        "seed": seed,
        "episodes": ours["episodes"],
        "navbench": ours,
    }
    if sb3:
        seconds = median(p["sb3"]["seconds"] for p in pairs)
        result["sb3"] = {**pairs[0]["sb3"], "seconds": seconds}
        result["speedup"] = median(p["speedup"] for p in pairs)
    result["pairs"] = [
        {"first": p["first"], "navbench_s": p["navbench"]["seconds"]}
        | ({"sb3_s": p["sb3"]["seconds"], "speedup": p["speedup"]} if sb3 else {})
        for p in pairs
    ]
    return {**result, "machine": machine_info()}
