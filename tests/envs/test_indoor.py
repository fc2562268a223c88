"""The environment contract of shared/DESIGN.md, number by number."""

import math

import numpy as np
import pytest

from navbench.envs import IndoorNavEnv
from tests.envs.conftest import place

DIAGONAL = math.hypot(60.0, 60.0)


def test_one_step_turns_first_then_moves_straight():
    env = IndoorNavEnv()
    place(env, start=[30.0, 30.0], goal=[55.0, 55.0], heading=0.3, speed=1.0)
    _, _, terminated, truncated, info = env.step(np.array([0.5, -0.4]))
    psi = 0.3 - 0.4 * math.pi / 4
    v = 1.0 + 0.5 * 1.0 * 1.0
    assert info["heading"] == pytest.approx(psi, abs=1e-12)
    assert info["speed"] == pytest.approx(v, abs=1e-12)
    np.testing.assert_allclose(
        info["position"], [30.0 + v * math.cos(psi), 30.0 + v * math.sin(psi)], atol=1e-12
    )
    assert not terminated and not truncated


def test_actions_are_clipped_and_speed_saturates():
    env = IndoorNavEnv()
    place(env, start=[30.0, 30.0], goal=[55.0, 55.0], heading=0.0, speed=1.5)
    _, _, _, _, info = env.step(np.array([7.0, -3.0]))
    assert info["speed"] == pytest.approx(2.0)  # 1.5 + 1 -> capped at max_speed
    assert info["heading"] == pytest.approx(-math.pi / 4)
    _, _, _, _, info = env.step(np.array([-1.0, 0.0]))
    _, _, _, _, info = env.step(np.array([-1.0, 0.0]))
    _, _, _, _, info = env.step(np.array([-1.0, 0.0]))
    assert info["speed"] == 0.0  # never negative


def test_heading_wraps_into_minus_pi_pi():
    env = IndoorNavEnv()
    place(env, start=[30.0, 30.0], goal=[55.0, 55.0], heading=3.0)
    _, _, _, _, info = env.step(np.array([0.0, 1.0]))
    assert info["heading"] == pytest.approx(3.0 + math.pi / 4 - 2 * math.pi)


def test_ray_angles_span_the_front_half_plane():
    env = IndoorNavEnv()
    np.testing.assert_allclose(env.unwrapped.ray_angles, np.linspace(-math.pi / 2, math.pi / 2, 12))


def _wall_distance(x, y, angle, size=60.0):
    dx, dy = math.cos(angle), math.sin(angle)
    ts = []
    if dx > 1e-12:
        ts.append((size - x) / dx)
    if dx < -1e-12:
        ts.append(-x / dx)
    if dy > 1e-12:
        ts.append((size - y) / dy)
    if dy < -1e-12:
        ts.append(-y / dy)
    return min(ts)


def test_observation_layout_by_hand():
    env = IndoorNavEnv()
    # Robot at (5, 30) facing west; a cylinder at (2, 30) straight ahead, goal due north.
    obs, info = place(
        env, start=[5.0, 30.0], goal=[5.0, 40.0], heading=math.pi, obstacles=[[2.0, 30.0]]
    )
    assert obs.dtype == np.float32 and obs.shape == (16,)
    angles = np.linspace(-math.pi / 2, math.pi / 2, 12)
    for i, rel in enumerate(angles):
        expected = min(_wall_distance(5.0, 30.0, math.pi + rel), 10.0)
        # the cylinder's silhouette: rays within asin(1/3) of straight ahead meet it
        dx, _dy = math.cos(math.pi + rel), math.sin(math.pi + rel)
        b = (2.0 - 5.0) * dx
        disc = b * b - (9.0 - 1.0)
        if disc >= 0 and b > 0:
            expected = min(expected, b - math.sqrt(disc))
        assert obs[i] == pytest.approx(expected / 10.0, abs=1e-6), i
    assert obs[12] == pytest.approx(10.0 / DIAGONAL, abs=1e-6)
    # goal bearing: absolute +pi/2, heading pi -> relative -pi/2
    assert obs[13] == pytest.approx(-1.0, abs=1e-6)
    assert obs[14] == pytest.approx(0.0, abs=1e-6)
    assert obs[15] == 0.0
    assert info["distance_to_goal"] == pytest.approx(10.0)


def test_goal_distance_feature_is_capped_at_one():
    env = IndoorNavEnv(arena_size=(200.0, 10.0), n_obstacles=0, min_start_goal_distance=5.0)
    obs, _ = place(env, start=[1.0, 5.0], goal=[199.0, 5.0])
    assert obs[12] == pytest.approx(198.0 / math.hypot(200.0, 10.0), abs=1e-6)
    env = IndoorNavEnv()
    obs, _ = place(env, start=[1.0, 1.0], goal=[59.0, 59.0])
    assert obs[12] <= 1.0


def test_path_crossing_a_cylinder_collides_at_the_contact_point():
    env = IndoorNavEnv()
    place(
        env, start=[9.0, 10.0], goal=[55.0, 55.0], heading=0.0, speed=1.0, obstacles=[[10.0, 10.9]]
    )
    # v' = 2, p' = (11, 10)
    _, _, terminated, truncated, info = env.step(np.array([1.0, 0.0]))
    contact = 1.0 - math.sqrt(1.0 - (1.81 - 1.25**2))
    assert terminated and not truncated
    assert info["collision"] and not info["is_success"]
    np.testing.assert_allclose(info["position"], [9.0 + contact, 10.0], atol=1e-12)
    assert info["speed"] == 0.0
    assert info["reward_terms"]["terminal"] == -100.0


def test_step_through_a_one_metre_gap_is_free():
    env = IndoorNavEnv()
    place(
        env,
        start=[9.0, 10.0],
        goal=[55.0, 55.0],
        heading=0.0,
        speed=1.0,
        obstacles=[[10.0, 8.5], [10.0, 11.5]],
    )
    _, _, terminated, _, info = env.step(np.array([1.0, 0.0]))
    assert not terminated and not info["collision"]
    np.testing.assert_allclose(info["position"], [11.0, 10.0], atol=1e-12)


def test_goal_passed_mid_step_is_a_success():
    env = IndoorNavEnv()
    place(env, start=[9.0, 10.0], goal=[10.0, 10.5], heading=0.0, speed=1.0)
    _, _reward, terminated, _, info = env.step(np.array([1.0, 0.0]))
    # neither endpoint is within 1 m of the goal, the segment is (0.5 m at x = 10)
    assert math.hypot(1.0, 0.5) > 1.0
    assert terminated and info["is_success"] and not info["collision"]
    assert info["reward_terms"]["terminal"] == 100.0


def test_goal_reached_before_a_contact_in_the_same_step_is_a_success():
    env = IndoorNavEnv()
    place(
        env, start=[9.0, 10.0], goal=[9.8, 10.0], heading=0.0, speed=1.0, obstacles=[[12.0, 10.0]]
    )
    _, _, terminated, _, info = env.step(np.array([1.0, 0.0]))
    assert terminated and info["is_success"] and not info["collision"]
    # the robot never passes through the cylinder: it stops at the contact point
    assert info["position"][0] == pytest.approx(12.0 - 1.25)


def test_wall_hit():
    env = IndoorNavEnv()
    place(env, start=[59.0, 30.0], goal=[5.0, 30.0], heading=0.0, speed=2.0)
    _, _, terminated, _, info = env.step(np.array([0.0, 0.0]))
    assert terminated and info["collision"]
    np.testing.assert_allclose(info["position"], [59.75, 30.0], atol=1e-12)


def test_time_limit_truncates_at_max_steps():
    env = IndoorNavEnv(max_steps=7)
    place(env, start=[30.0, 30.0], goal=[55.0, 55.0])
    for step in range(1, 8):
        _, _, terminated, truncated, info = env.step(np.array([-1.0, 0.0]))
        assert not terminated
        assert truncated == (step == 7)
    assert info["steps"] == 7


def test_reward_is_the_sum_of_its_terms():
    env = IndoorNavEnv(n_obstacles=200)
    env.reset(seed=5)
    rng = np.random.default_rng(0)
    for _ in range(50):
        _, reward, terminated, truncated, info = env.step(rng.uniform(-1, 1, 2))
        assert reward == pytest.approx(sum(info["reward_terms"].values()))
        if terminated or truncated:
            env.reset()


def test_reward_terms_by_hand():
    env = IndoorNavEnv(
        reward={"progress": 2.0, "time": 0.1, "proximity": 0.5, "proximity_distance": 1.0}
    )
    # moving 1 m straight at the goal, far from anything
    place(env, start=[30.0, 30.0], goal=[30.0, 55.0], heading=math.pi / 2, speed=0.0)
    _, _reward, _, _, info = env.step(np.array([1.0, 0.0]))
    terms = info["reward_terms"]
    assert terms["progress"] == pytest.approx(2.0)
    assert terms["time"] == pytest.approx(-0.1)
    assert terms["proximity"] == 0.0
    assert terms["terminal"] == 0.0
    # 0.5 m from a wall (clearance 0.25 m after subtracting the robot radius)
    place(env, start=[0.75, 30.0], goal=[0.75, 55.0], heading=math.pi / 2)
    _, _, _, _, info = env.step(np.array([0.0, 0.0]))
    assert info["clearance"] == pytest.approx(0.5)
    assert info["reward_terms"]["proximity"] == pytest.approx(-0.5 * (1 - 0.5))


def test_info_keys_on_reset_and_step():
    env = IndoorNavEnv()
    keys = {
        "position",
        "heading",
        "speed",
        "distance_to_goal",
        "is_success",
        "collision",
        "reward_terms",
    }
    _, info = env.reset(seed=1)
    assert keys <= set(info)
    _, _, _, _, info = env.step(env.action_space.sample())
    assert keys <= set(info)
    assert env.unwrapped.obstacles.shape == (150, 2)
    assert env.unwrapped.goal.shape == (2,)
    assert env.unwrapped.arena_size == (60.0, 60.0)


def test_explicit_start_inside_an_obstacle_is_refused():
    env = IndoorNavEnv()
    with pytest.raises(ValueError, match=r"options\.start"):
        place(env, start=[10.0, 10.2], goal=[50.0, 50.0], obstacles=[[10.0, 10.0]])
    with pytest.raises(ValueError, match="options: unknown"):
        env.reset(options={"strat": [1, 2]})


def test_partial_scenario_keeps_the_given_layout_and_draws_the_rest():
    env = IndoorNavEnv()
    obstacles = np.array([[10.0, 10.0], [20.0, 20.0]])
    env.reset(seed=3, options={"obstacles": obstacles})
    np.testing.assert_array_equal(env.unwrapped.obstacles, obstacles)
    assert np.linalg.norm(env.unwrapped.goal - env.unwrapped.start) >= 50.0
