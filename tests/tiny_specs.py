"""Run specs small enough for tests: a 24 m room, few cylinders, tiny networks."""

import copy


def tiny_spec(
    episodes: int, validate_every: int, validation_episodes: int, experiment: str
) -> dict:
    """A two-seed TD3 spec that trains in a few seconds."""
    return copy.deepcopy(
        {
            "env": {
                "arena_size": [24.0, 24.0],
                "n_obstacles": [0, 5],
                "min_start_goal_distance": 10.0,
                "max_steps": 30,
            },
            "algo": {
                "name": "td3",
                "learning_starts": 100,
                "batch_size": 16,
                "buffer_size": 2000,
                "hidden": [16, 16],
            },
            "train": {
                "episodes": episodes,
                "seeds": [0, 1],
                "robots_per_agent": 2,
                "validate_every": validate_every,
                "validation_episodes": validation_episodes,
            },
            "tracking": {"experiment": experiment},
        }
    )
