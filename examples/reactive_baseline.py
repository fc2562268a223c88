"""Success rate of the sensor-only reactive controller on held-out IndoorNav scenarios.

    python examples/reactive_baseline.py [--robots 500] [--seed 10000]

All episodes of one obstacle count run as one batch (navbench.evaluation.episodes.run_episodes); the
scenario seeds are seed, seed + 1, ...
"""

from __future__ import annotations

import argparse

from navbench.agents.baselines.reactive import ReactiveController
from navbench.envs import IndoorNavConfig
from navbench.evaluation.episodes import run_episodes


def success_rate(obstacles: int, robots: int, seed: int) -> tuple[float, float]:
    """(success rate, collision rate) over one episode per scenario seed."""
    params = {"n_obstacles": obstacles}
    results = run_episodes(
        ReactiveController(IndoorNavConfig(**params)), range(seed, seed + robots), params
    )
    return (
        sum(r.success for r in results) / len(results),
        sum(r.collision for r in results) / len(results),
    )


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
