"""Bad parameters raise a ValueError that names the parameter."""

import gymnasium as gym
import pytest

from navbench.envs import ENV_ID, IndoorNavConfig, IndoorNavEnv


@pytest.mark.parametrize(
    ("params", "name"),
    [
        ({"obstacle_radius": -1.0}, "obstacle_radius"),
        ({"robot_radius": 0.0}, "robot_radius"),
        ({"n_obstacles": 401}, "n_obstacles"),
        ({"n_obstacles": (150, 500)}, "n_obstacles"),
        ({"n_obstacles": (200, 100)}, "n_obstacles"),
        ({"n_obstacles": -3}, "n_obstacles"),
        ({"action_fault": "sideways"}, "action_fault"),
        ({"action_fault_prob": 1.5}, "action_fault_prob"),
        ({"action_fault_prob": -0.1}, "action_fault_prob"),
        ({"sensor_noise_std": -0.1}, "sensor_noise_std"),
        ({"max_steps": 0}, "max_steps"),
        ({"arena_size": (60.0, -1.0)}, "arena_size"),
        ({"arena_size": None}, "arena_size"),  # the map world's leave-it-out is not this one's
        ({"arena_size": 60.0}, "arena_size"),
        ({"reward": {"success": -5.0}}, "reward.success"),
    ],
)
def test_bad_parameter_is_named(params, name):
    with pytest.raises(ValueError, match=rf"^{name}: "):
        IndoorNavConfig(**params)
    with pytest.raises(ValueError, match=rf"^{name}: "):
        gym.make(ENV_ID, **params)


def test_unknown_parameter_is_a_type_error():
    with pytest.raises(TypeError, match="sensor_rang"):
        IndoorNavEnv(sensor_rang=5.0)


def test_error_message_says_what_is_allowed():
    with pytest.raises(ValueError, match="use at most 400"):
        IndoorNavConfig(n_obstacles=401)
    with pytest.raises(ValueError, match="none, delay, runaway"):
        IndoorNavConfig(action_fault="stuck")
