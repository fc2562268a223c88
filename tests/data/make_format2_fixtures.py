"""How tests/data/*_format2*.pt were made: with navbench 0.2's code (commit f97fc44, the last
before the metrics and layer changes), so that tests/training/test_checkpoints.py can check that
later code still resumes navbench 0.2 checkpoints and runs its policy files as it did.

    git worktree add /tmp/nb02 f97fc44
    PYTHONPATH=/tmp/nb02 python tests/data/make_format2_fixtures.py

It writes, for TD3 (with replay noise: dl-td3) and SAC: a trainer checkpoint after 150 steps,
what 60 more steps gave (each finished episode, the update count, agent 0's actor, the
observations), a policy file of agent 1 and its actions on 64 observations.
"""

from pathlib import Path

import numpy as np
import torch

from navbench.agents import ALGOS
from navbench.training.trainer import PopulationTrainer

HERE = Path(__file__).resolve().parent
ENV = {
    "arena_size": (24.0, 24.0),
    "n_obstacles": (0, 12),
    "min_start_goal_distance": 10.0,
    "max_steps": 40,
    "sensor_noise_std": 0.02,
}
SMALL = {"hidden": (16, 16), "learning_starts": 64, "batch_size": 16, "buffer_size": 500}


def main() -> None:
    obs = torch.from_numpy(np.random.default_rng(7).random((64, 16)).astype(np.float32))
    for algo, extra in (("td3", {"replay_noise_std": 0.05}), ("sac", {})):
        config = ALGOS.get(algo).make_config(**SMALL, **extra)
        trainer = PopulationTrainer([config] * 2, [4, 9], ENV, robots_per_agent=2, algo=algo)
        for _ in range(150):
            trainer.step()
        trainer.save(HERE / f"trainer_format2_{algo}.pt")
        trainer.policy(1).save(HERE / f"policy_format2_{algo}.pt")
        records = [r for _ in range(60) for r in trainer.step()]
        torch.save(
            {
                "records": [
                    [r.agent, r.episode, r.length, int(r.success), r.episode_return]
                    for r in records
                ],
                "updates": trainer.population.updates,
                "actor": trainer.population.actor_weights(0),
                "obs": torch.from_numpy(trainer.obs.copy()),
                "policy_obs": obs,
                "policy_actions": torch.from_numpy(
                    PopulationTrainer.from_checkpoint(HERE / f"trainer_format2_{algo}.pt").policy(
                        1
                    )(obs.numpy())
                ),
            },
            HERE / f"trainer_format2_{algo}_continued.pt",
        )


if __name__ == "__main__":
    main()
