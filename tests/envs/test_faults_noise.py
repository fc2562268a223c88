"""Actuation faults and sensor noise: rates, substitutes and statistics."""

import numpy as np
import pytest

from navbench.envs import IndoorNavVectorEnv


def _run(steps, **params):
    env = IndoorNavVectorEnv(num_envs=64, n_obstacles=0, **params)
    env.reset(seed=0)
    rng = np.random.default_rng(1)
    records = []
    for _ in range(steps):
        action = rng.uniform(-1, 1, (64, 2)).astype(np.float32)
        previous = env.core.executed_action.copy()
        steps_before = env.core.steps.copy()
        _, _, _, _, info = env.step(action)
        records.append((action, previous, steps_before, info))
    return records


def test_delay_replaces_about_p_of_the_actions_by_the_previous_one():
    p = 0.3
    records = _run(200, action_fault="delay", action_fault_prob=p)
    replaced, total = 0, 0
    for action, previous, steps_before, info in records:
        stepped = info["steps"] > steps_before  # robots not being autoreset
        rep = info["action_replaced"] & stepped
        replaced += rep.sum()
        total += stepped.sum()
        # a replaced command is the previously executed action (zero at an episode's start)
        expected = np.where((steps_before == 0)[:, None], 0.0, previous)
        np.testing.assert_allclose(info["executed_action"][rep], expected[rep])
        kept = stepped & ~info["action_replaced"]
        np.testing.assert_allclose(info["executed_action"][kept], action[kept], rtol=1e-6)
    rate = replaced / total
    sigma = np.sqrt(p * (1 - p) / total)
    assert abs(rate - p) < 4 * sigma


def test_runaway_replaces_about_p_of_the_actions_by_uniform_ones():
    p = 0.3
    records = _run(200, action_fault="runaway", action_fault_prob=p)
    subs, replaced, total = [], 0, 0
    for _action, _, steps_before, info in records:
        stepped = info["steps"] > steps_before
        rep = info["action_replaced"] & stepped
        replaced += rep.sum()
        total += stepped.sum()
        subs.append(info["executed_action"][rep])
    subs = np.concatenate(subs)
    assert abs(replaced / total - p) < 4 * np.sqrt(p * (1 - p) / total)
    assert subs.min() >= -1.0 and subs.max() <= 1.0
    # uniform on [-1, 1]: mean 0, variance 1/3
    assert np.abs(subs.mean(axis=0)).max() < 0.05
    assert np.abs(subs.var(axis=0) - 1 / 3).max() < 0.03


def test_no_fault_means_the_command_is_executed():
    for _action, _, _steps_before, info in _run(20, action_fault="delay", action_fault_prob=0.0):
        assert not info["action_replaced"].any()


def test_certain_delay_keeps_the_robot_at_rest():
    for _, _, _, info in _run(10, action_fault="delay", action_fault_prob=1.0):
        assert (info["executed_action"] == 0).all()
        assert (info["speed"] == 0).all()


def test_sensor_noise_has_the_requested_std_and_stays_in_range():
    std = 0.05
    clean = IndoorNavVectorEnv(num_envs=200, n_obstacles=200)
    noisy = IndoorNavVectorEnv(num_envs=200, n_obstacles=200, sensor_noise_std=std)
    a, _ = clean.reset(seed=7)
    b, _ = noisy.reset(seed=7)
    rng = np.random.default_rng(0)
    diffs = []
    for _ in range(20):
        # same scenarios, same dynamics: only the readings differ
        np.testing.assert_array_equal(a[:, 12:], b[:, 12:])
        interior = (a[:, :12] > 0.2) & (a[:, :12] < 0.8)
        diffs.append((b[:, :12] - a[:, :12])[interior])
        assert b[:, :12].min() >= 0.0 and b[:, :12].max() <= 1.0
        action = rng.uniform(-1, 1, (200, 2))
        a = clean.step(action)[0]
        b = noisy.step(action)[0]
    diffs = np.concatenate(diffs)
    assert diffs.size > 2000
    assert np.mean(diffs) == pytest.approx(0.0, abs=4 * std / np.sqrt(diffs.size))
    assert np.std(diffs) == pytest.approx(std, rel=0.05)


def test_noise_and_faults_do_not_change_the_scenarios():
    clean = IndoorNavVectorEnv(num_envs=8)
    faulty = IndoorNavVectorEnv(
        num_envs=8, action_fault="runaway", action_fault_prob=0.5, sensor_noise_std=0.1
    )
    clean.reset(seed=3)
    faulty.reset(seed=3)
    for i in range(8):
        np.testing.assert_array_equal(clean.core.obstacles[i], faulty.core.obstacles[i])
    np.testing.assert_array_equal(clean.core.goal, faulty.core.goal)
