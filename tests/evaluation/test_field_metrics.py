"""The navigation field's metrics, each on a hand-made trajectory with a known answer."""

import math

import numpy as np
import pytest

from navbench.envs.trajectory import Trajectory, TrajectoryRecorder
from navbench.evaluation import field_metrics as fm


def _trajectory(xs, success=True, shortest=math.nan, **kw):
    """A robot driving along the x axis through ``xs`` (m), one sample per step, towards a goal
    at the last x (or ``goal``)."""
    steps = len(xs) - 1
    n = steps + 1
    defaults = {
        "position": np.column_stack([np.asarray(xs, float), np.zeros(n)]),
        "heading": np.zeros(n),
        "speed": np.zeros(n),
        "clearance": np.ones(n),
        "pedestrian_gap": None,
        "command": np.zeros((steps, 2)),
        "decision_s": np.full(steps, 1e-3),
        "success": success,
        "goal": np.array([float(xs[-1]), 0.0]),
        "shortest_path_m": shortest,
        "dt": 1.0,
        "max_speed": 2.0,
    }
    return Trajectory(**{**defaults, **kw})


def test_path_efficiency_is_shortest_over_driven_for_successes_only():
    t = _trajectory([0, 5, 10], shortest=8.0)
    assert t.path_length_m == 10.0 and fm.path_efficiency(t) == pytest.approx(0.8)
    assert fm.path_efficiency(_trajectory([0, 5, 10], shortest=12.0)) == 1.0  # capped at 1
    assert math.isnan(fm.path_efficiency(_trajectory([0, 5, 10], success=False, shortest=8.0)))
    assert math.isnan(fm.path_efficiency(_trajectory([0, 5, 10])))  # not planned
    assert math.isnan(fm.path_efficiency(_trajectory([0, 5, 10], shortest=math.inf)))


def test_soft_spl_credits_a_failure_with_its_progress():
    # stopped 4 m short of a goal 10 m away after driving 6 m along an 8 m plan... of 10 m
    t = _trajectory([0, 3, 6], success=False, shortest=10.0, goal=np.array([10.0, 0.0]))
    assert fm.soft_spl(t) == pytest.approx((1 - 4 / 10) * 10 / 10)
    # driving away from the goal gives no progress, not a negative one
    back = _trajectory([0, -2], success=False, shortest=10.0, goal=np.array([10.0, 0.0]))
    assert fm.soft_spl(back) == 0.0
    # a success on a detour: progress 1 x efficiency
    detour = _trajectory([0, 6, 12, 10], shortest=10.0)
    assert fm.soft_spl(detour) == pytest.approx(10 / 14)


@pytest.mark.parametrize(
    ("seconds", "expected"),
    [(50, 10 / 50), (25, 10 / 40), (15, 10 / 40), (100, 10 / 80)],  # optimal 20 m / 2 m/s = 10 s
)
def test_barn_score_clips_the_time_between_four_and_eight_times_the_optimal(seconds, expected):
    # as the BARN Challenge's evaluation script: optimal / clip(actual, 4 optimal, 8 optimal)
    t = _trajectory(np.linspace(0, 20, seconds + 1), shortest=20.0)
    assert t.time_s == seconds and fm.barn_score(t) == pytest.approx(expected)
    failed = _trajectory(np.linspace(0, 20, seconds + 1), success=False, shortest=20.0)
    assert fm.barn_score(failed) == 0.0


@pytest.mark.parametrize("dt", [1.0, 0.5])
def test_speed_jerk_of_a_cubic_speed_profile(dt):
    times = dt * np.arange(8)
    t = _trajectory(np.zeros(8), speed=times**3 / 6, dt=dt)  # v = t^3 / 6: jerk 1 m/s^3
    assert fm.speed_jerk(t) == pytest.approx(1.0)
    assert fm.speed_jerk(_trajectory(np.zeros(8), speed=2.0 * times)) == pytest.approx(0.0)
    assert math.isnan(fm.speed_jerk(_trajectory(np.zeros(3))))  # 3 samples: no jerk


def test_heading_jerk_unwraps_a_steady_turn_across_pi():
    turning = (2.5 + 1.0 * np.arange(8) + np.pi) % (2 * np.pi) - np.pi  # wraps past +-pi
    assert np.abs(np.diff(turning)).max() > 5  # the wrap is in the data
    t = _trajectory(np.zeros(8), heading=turning)
    assert fm.heading_jerk(t) == pytest.approx(0.0, abs=1e-12)
    cubic = _trajectory(np.zeros(6), heading=0.05 * np.arange(6.0) ** 3 / 6)
    assert fm.heading_jerk(cubic) == pytest.approx(0.05)


def test_command_change_is_the_mean_absolute_step_over_both_components():
    commands = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [-1.0, 1.0]])
    t = _trajectory([0, 1, 2, 3, 4], command=commands)
    # |changes|: (1, 0), (0, 1), (2, 0) -> mean 4 / 6
    assert fm.command_change(t) == pytest.approx(4 / 6)
    assert math.isnan(fm.command_change(_trajectory([0, 1])))


def test_pedestrian_metrics_count_the_steps_that_end_too_close():
    gaps = np.array([0.1, 0.4, 0.3, 1.0, 0.6])  # the start (not counted), then 4 steps
    t = _trajectory([0, 1, 2, 3, 4], pedestrian_gap=gaps, dt=0.5)
    assert fm.pedestrian_close_time(t) == pytest.approx(2 * 0.5)
    assert fm.pedestrian_close_fraction(t) == pytest.approx(2 / 4)
    assert fm.pedestrian_separation(t) == pytest.approx(0.3)
    alone = _trajectory([0, 1, 2])
    assert all(
        math.isnan(f(alone))
        for f in (fm.pedestrian_close_time, fm.pedestrian_close_fraction, fm.pedestrian_separation)
    )


def test_decision_time_is_the_mean_per_decision_in_ms():
    t = _trajectory([0, 1, 2], decision_s=np.array([0.001, 0.003]))
    assert fm.decision_time(t) == pytest.approx(2.0)


def test_the_recorder_measures_pedestrian_gaps_surface_to_surface_and_shares_call_time():
    class Config:
        robot_radius, pedestrian_radius, dt, max_speed = 0.25, 0.3, 1.0, 2.0

    def info(x):
        return {
            "position": np.array([[x, 0.0], [0.0, 0.0]]),
            "clearance": np.ones(2),
            "heading": np.zeros(2),
            "speed": np.ones(2),
            "pedestrians": np.array([[[3.0, 0.0], [0.0, 9.0]], [[0.0, 1.0], [5.0, 5.0]]]),
        }

    recorder = TrajectoryRecorder(info(0.0), Config(), np.array([[10.0, 0.0], [0.0, 5.0]]))
    recorder.step(np.array([[0.0, 2.0], [0.5, -0.5]]), info(1.0), seconds=0.004)
    first = recorder.trajectory(0, 1, success=False)
    # robot 0: nearest pedestrian 3 m, then 2 m away (centres), minus 0.25 + 0.3
    np.testing.assert_allclose(first.pedestrian_gap, [3 - 0.55, 2 - 0.55])
    np.testing.assert_array_equal(first.command, [[0.0, 1.0]])  # clipped to [-1, 1]
    assert first.decision_s.tolist() == [0.002] and first.path_length_m == 1.0
    second = recorder.trajectory(1, 1, success=True)
    np.testing.assert_allclose(second.pedestrian_gap, [1 - 0.55, 1 - 0.55])
