"""Success rate of the sensor-only reactive controller on held-out IndoorNav scenarios.

    python examples/reactive_baseline.py [--robots 500] [--seed 10000]

All robots of one obstacle count run as one native vector env (one episode each, autoreset
disabled); the scenario seeds are seed, seed + 1, ...
"""

from __future__ import annotations

import argparse

import numpy as np

from navbench.algos.reactive import ReactiveController
from navbench.envs import IndoorNavVectorEnv


def success_rate(obstacles: int, robots: int, seed: int) -> tuple[float, float]:
    """(success rate, collision rate) over one episode per robot."""
    env = IndoorNavVectorEnv(num_envs=robots, n_obstacles=obstacles, autoreset_mode="Disabled")
    controller = ReactiveController(env.config)
    obs, _ = env.reset(seed=seed)
    active = np.ones(robots, dtype=bool)
    success = np.zeros(robots, dtype=bool)
    collision = np.zeros(robots, dtype=bool)
    while active.any():
        obs, _, terminated, truncated, info = env.step(controller(obs))
        finished = terminated | truncated
        done = finished & active
        success |= done & info["is_success"]
        collision |= done & info["collision"]
        active &= ~done
        if active.any() and finished.any():
            # park finished robots on a fresh episode; only first episodes are counted
            obs, _ = env.reset(options={"reset_mask": finished})
    return float(success.mean()), float(collision.mean())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", type=int, default=500)
    parser.add_argument("--seed", type=int, default=10_000)
    args = parser.parse_args()
    for obstacles in (100, 150, 200):
        ok, crash = success_rate(obstacles, args.robots, args.seed)
        print(f"{obstacles} obstacles: success {ok:.1%}, collision {crash:.1%}")


if __name__ == "__main__":
    main()
