"""IndoorNavDynamic-v0: pedestrians are seen, hit, kept out of walls and cylinders, fixed by
the seed, and part of an exact resume; IndoorNav-v0 is unchanged by the hooks they use."""

import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from navbench.envs import DynamicNavConfig, DynamicNavEnv, DynamicNavVectorEnv

ROOM = {"arena_size": (20.0, 20.0), "n_obstacles": 0, "min_start_goal_distance": 10.0}


def _env(**params):
    env = DynamicNavEnv(**{**ROOM, "n_pedestrians": 1, **params})
    env.reset(seed=0, options={"start": [5.0, 10.0], "goal": [18.0, 10.0], "heading": 0.0})
    return env


def _place(env, x, y, heading=0.0, speed=0.0):
    core = env.unwrapped._core
    core.ped_position[0, 0] = (x, y)
    core.ped_heading[0, 0] = heading
    core.ped_speed[0, 0] = speed
    core._sense(np.array([0]))
    return core


def test_it_is_a_gymnasium_env_with_pedestrians_in_info():
    check_env(gym.make("navbench/IndoorNavDynamic-v0").unwrapped)
    _, info = gym.make("navbench/IndoorNavDynamic-v0", n_pedestrians=5).reset(seed=1)
    assert info["pedestrians"].shape == (5, 2)


def test_the_rays_see_a_pedestrian():
    env = _env(n_rays=13)  # a ray straight ahead
    core = _place(env, 8.0, 10.0)  # 3 m ahead
    middle = 6
    assert core.ray_angles[middle] == pytest.approx(0.0)
    assert core.readings[0, middle] == pytest.approx(3.0 - 0.3)
    side = core.ray_angles[middle + 1]  # pi/12 off: misses a 0.3 m disc 3 m ahead
    assert 3.0 * math.sin(side) > 0.3 and core.readings[0, middle + 1] == pytest.approx(10.0)
    assert core.clearance[0] == pytest.approx(min(1.0, 3.0 - 0.3 - 0.25))


def test_a_pedestrian_walking_into_a_standing_robot_is_a_collision():
    env = _env()
    _place(env, 6.2, 10.0, heading=math.pi, speed=1.0)  # 0.65 m of gap, closing at 1 m/s
    _, reward, terminated, _, info = env.step(np.array([0.0, 0.0]))
    assert terminated and info["collision"] and not info["is_success"]
    assert reward == pytest.approx(-100.0 - 0.05 + env.unwrapped._core.reward_terms["proximity"][0])


def test_the_robot_driving_into_a_pedestrian_stops_at_the_contact():
    env = _env()
    core = _place(env, 6.8, 10.0)  # a standing pedestrian 1.8 m ahead
    core.speed[0] = 2.0
    env.step(np.array([0.0, 0.0]))  # 2 m planned; contact after 1.8 - 0.55 = 1.25 m
    assert core.collision[0] and core.position[0, 0] == pytest.approx(5.0 + 1.25)
    # a pedestrian beside the path is no contact
    env = _env()
    core = _place(env, 6.5, 11.0)
    core.speed[0] = 1.0
    env.step(np.array([0.0, 0.0]))
    assert not core.collision[0]


def test_pedestrians_never_enter_walls_or_cylinders_and_turn_away():
    env = DynamicNavVectorEnv(num_envs=4, n_obstacles=200, n_pedestrians=12)
    env.reset(seed=7)
    core = env.core
    cfg = core.config
    turned = 0
    for _ in range(80):
        before = core.ped_heading.copy()
        env.step(np.zeros((4, 2)))
        turned += int((core.ped_heading != before).sum())
        x, y = core.ped_position[..., 0], core.ped_position[..., 1]
        assert (x >= cfg.pedestrian_radius).all() and (x <= 60 - cfg.pedestrian_radius).all()
        assert (y >= cfg.pedestrian_radius).all() and (y <= 60 - cfg.pedestrian_radius).all()
        for robot in range(4):
            centres = core.obstacles[robot]
            d = np.hypot(*(core.ped_position[robot][:, None, :] - centres[None]).transpose(2, 0, 1))
            assert d.min() >= cfg.obstacle_radius + cfg.pedestrian_radius - 1e-9
    assert turned > 20  # they do meet walls and cylinders, and turn


def test_a_seed_fixes_the_walkers_and_single_equals_vector():
    single = DynamicNavEnv(n_obstacles=120)
    vector = DynamicNavVectorEnv(num_envs=3, n_obstacles=120)
    single.reset(seed=12)
    vector.reset(seed=10)
    actions = np.random.default_rng(0).uniform(-0.2, 0.2, size=(30, 3, 2))
    steps = 0
    for a in actions:
        done = single.step(a[2])[2:4]
        vector.step(a)
        np.testing.assert_array_equal(single._core.ped_position[0], vector.core.ped_position[2])
        np.testing.assert_array_equal(single._core.obs[0], vector.core.obs[2])
        steps += 1
        if any(done):  # the vector env resets robot 2 now; the single env would need a reset
            break
    assert steps >= 3


def test_state_dict_continues_exactly():
    a = DynamicNavVectorEnv(num_envs=3, n_obstacles=150, autoreset_mode="SameStep")
    a.reset(seed=3)
    actions = np.random.default_rng(1).uniform(-1, 1, size=(40, 3, 2))
    for x in actions[:20]:
        a.step(x)
    b = DynamicNavVectorEnv(num_envs=3, n_obstacles=150, autoreset_mode="SameStep")
    b.load_state_dict(a.state_dict())
    for x in actions[20:]:
        out_a, out_b = a.step(x), b.step(x)
        np.testing.assert_array_equal(out_a[0], out_b[0])
        np.testing.assert_array_equal(out_a[4]["pedestrians"], out_b[4]["pedestrians"])


def test_without_pedestrians_it_is_indoornav():
    from navbench.envs import IndoorNavVectorEnv

    dynamic = DynamicNavVectorEnv(num_envs=4, n_pedestrians=0, n_obstacles=150)
    static = IndoorNavVectorEnv(num_envs=4, n_obstacles=150)
    dynamic.reset(seed=0)
    static.reset(seed=0)
    for a in np.random.default_rng(2).uniform(-1, 1, size=(50, 4, 2)):
        np.testing.assert_array_equal(dynamic.step(a)[0], static.step(a)[0])


def test_bad_pedestrian_parameters_name_the_field():
    with pytest.raises(ValueError, match="pedestrian_speed: must be a"):
        DynamicNavConfig(pedestrian_speed=(2.0, 1.0))
    with pytest.raises(ValueError, match="n_pedestrians: must be an integer"):
        DynamicNavConfig(n_pedestrians=-1)
