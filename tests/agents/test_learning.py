"""Short learning tests on an easy setting: each algorithm must actually learn to navigate.

Small room, few cylinders, a goal 10+ m away; 8 robots per agent, 4 updates per step; about a
minute of CPU each. Measured on the CI machine at 2 500 episodes (200 held-out episodes, other
seeds than the test's): DDPG 95 %, DL-DDPG 91 %, TD3 92 %. SAC, on the test's own 100 episodes
(its run printed every 500 episodes): 72, 83, 96, 97, 96 %, about 65 s. With the actor loss's
sign flipped the TD3 test ends far below the bar (checked by hand; see the closing note of the
agents issue).
"""

import pytest

from navbench.agents import ALGOS
from navbench.evaluation.episodes import evaluation_seeds, run_episodes, success_rate
from navbench.training.trainer import PopulationTrainer, configure_torch_threads

EASY_ENV = {
    "arena_size": (24.0, 24.0),
    "n_obstacles": (0, 12),
    "min_start_goal_distance": 10.0,
    "max_steps": 60,
}
EASY = {
    "learning_starts": 2000,
    "updates_per_step": 4,
    "batch_size": 128,
    "buffer_size": 50_000,
    "actor_lr": 1e-3,
    "critic_lr": 1e-3,
    "hidden": (64, 64),
}


@pytest.mark.learning
@pytest.mark.parametrize(
    ("algo", "episodes"), [("ddpg", 2500), ("dl-ddpg", 2500), ("td3", 2500), ("sac", 2500)]
)
def test_algorithm_learns_easy_navigation(algo, episodes):
    configure_torch_threads(1)
    config = ALGOS.get(algo).make_config(**EASY)
    trainer = PopulationTrainer([config], [0], EASY_ENV, robots_per_agent=8, algo=algo)
    assert trainer.run(episodes)
    results = run_episodes(trainer.policy(0), evaluation_seeds(100), EASY_ENV)
    rate = success_rate(results)
    assert rate >= 0.8, f"{algo}: {rate:.0%} success on 100 held-out episodes"
