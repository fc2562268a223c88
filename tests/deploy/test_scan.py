"""The scan adapter: a dense laser scan cast in the world at the robot's pose, with the goal in
the robot's frame and its speed, gives the world's own observation; bad scans get one line."""

import math
import re
from dataclasses import replace

import numpy as np
import pytest

from navbench.deploy import observation_layout, scan_observation
from navbench.envs import make

#: Beams per gap between two of the world's rays (the world's rays are among the beams).
DENSITY = 8


def _dense_scan(core, robot, n_rays):
    """A full-circle scan of the world's geometry (static obstacles and walls) from the
    robot's pose, as a ``LaserScan`` would give it."""
    increment = math.pi / ((n_rays - 1) * DENSITY)
    angle_min = -math.pi
    count = round(2 * math.pi / increment)
    angles = angle_min + increment * np.arange(count)
    psi = core.heading[robot] + angles
    x, y = core.position[robot]
    idx = np.array([robot])
    ranges = core._static_readings(
        idx, np.full((1, 1), x), np.full((1, 1), y), np.cos(psi)[None, :], np.sin(psi)[None, :]
    )[0]
    return ranges, angle_min, increment


def _goal_in_robot_frame(core, robot):
    dx, dy = core.goal[robot] - core.position[robot]
    c, s = math.cos(core.heading[robot]), math.sin(core.heading[robot])
    return (c * dx + s * dy, -s * dx + c * dy)


@pytest.mark.parametrize(
    "world, params",
    [
        ("navbench/IndoorNav-v0", {"n_obstacles": 150}),
        ("navbench/IndoorNavMap-v0", {"map": "willow"}),
    ],
)
def test_a_dense_scan_cast_in_the_world_gives_the_worlds_observation(world, params):
    env = make(world, num_envs=6, **params)
    obs, _ = env.reset(seed=list(range(6)))
    rng = np.random.default_rng(0)
    for _ in range(4):  # robots under way: speed, heading and goal bearing all non-trivial
        obs, *_ = env.step(rng.uniform(-0.2, 1.0, (6, 2)).astype(np.float32))
    core = env.core
    layout = observation_layout(world, params)
    for robot in range(6):
        ranges, angle_min, increment = _dense_scan(core, robot, layout.n_rays)
        adapted = scan_observation(
            layout,
            ranges,
            angle_min,
            increment,
            range_max=layout.sensor_range_m,
            goal_xy=_goal_in_robot_frame(core, robot),
            speed=float(core.speed[robot]),
        )
        np.testing.assert_allclose(adapted, obs[robot], rtol=0, atol=1e-6)


def _layout():
    return observation_layout("navbench/IndoorNav-v0")


def test_readings_follow_rep_117():
    layout = _layout()
    ranges = np.full(181, 4.0)
    ranges[0], ranges[15], ranges[30], ranges[45] = np.inf, -np.inf, np.nan, 0.01
    obs = scan_observation(
        layout, ranges, -math.pi / 2, math.pi / 180, 12.0, (3.0, 0.0), 1.0, range_min=0.05
    )
    # rays at -90, -73.6, -57.3, -40.9 degrees read beams 0, 16, 33, 49: only beam 0 is special
    assert obs[0] == 1.0  # no return: the full range
    assert obs[1] == pytest.approx(0.4)
    ranges[[16, 33, 49]] = -np.inf, np.nan, 0.01
    obs = scan_observation(
        layout, ranges, -math.pi / 2, math.pi / 180, 12.0, (3.0, 0.0), 1.0, range_min=0.05
    )
    assert obs[1:4].tolist() == [0.0, 0.0, 0.0]  # too close, invalid, below range_min: 0 m
    assert obs[12:16] == pytest.approx([3.0 / layout.goal_scale_m, 0.0, 1.0, 0.5])


def test_a_scan_that_misses_the_rays_or_sees_less_far_is_refused_in_one_line():
    layout = _layout()
    front = np.full(91, 3.0)  # -45 to +45 degrees only
    with pytest.raises(
        ValueError,
        match=r"^angle_min, angle_increment: the scan covers -0.785 to 0.785 rad, the policy's "
        r"rays -1.571 to 1.571 rad \(the one at -1.571 is outside it\)",
    ):
        scan_observation(layout, front, -math.pi / 4, math.pi / 180, 12.0, (1.0, 0.0), 0.0)
    with pytest.raises(ValueError, match=r"^range_max: 3.5 m is below the policy's sensor range"):
        scan_observation(layout, np.ones(360), -math.pi, math.pi / 180, 3.5, (1.0, 0.0), 0.0)


def test_a_scan_whose_geometry_cannot_be_the_robots_is_refused_in_one_line():
    """Seen in a walk: angles in degrees (360 beams 1 rad apart), 720 beams of 1 degree, two
    beams over a turn, range_min above range_max and a 3-value goal all gave an observation."""
    layout = _layout()
    deg = math.pi / 180
    for args, said in (
        ((np.full(360, 5.0), -180.0, 1.0, 12.0, (3, 0)), "angle_increment: 360 beams 1 rad apart"),
        ((np.full(720, 5.0), -math.pi, deg, 12.0, (3, 0)), "span 12.549 rad, more than a turn"),
        ((np.full(2, 5.0), -math.pi, math.pi, 12.0, (3, 0)), "wider than the policy's rays"),
        ((np.full(8, 5.0), -math.pi, math.pi / 4, 12.0, (3, 0)), "use a denser scan"),
        ((np.full(360, 5.0), -math.pi, deg, 12.0, (3, 0, 1)), "goal_xy: expected two numbers"),
    ):
        with pytest.raises(ValueError, match=re.escape(said)):
            scan_observation(layout, *args, 0.0)
    with pytest.raises(ValueError, match=r"^range_min: 20 m is above range_max \(12 m\)"):
        scan_observation(layout, np.ones(360), -math.pi, deg, 12.0, (3, 0), 0.0, range_min=20)


def test_a_full_circle_whose_increment_counts_n_minus_1_gaps_is_a_scan():
    """Gazebo's (TurtleBot3's model: 360 samples to 6.28 rad) and some drivers' increments
    are a turn over n - 1 gaps: 360 of them come to just over 2 pi, and must not be refused
    (a review: the first check of the span was)."""
    layout = _layout()
    increment = float(np.float32(6.28 / 359))
    ranges = 1.0 + np.abs(np.sin(increment * np.arange(360)))
    obs = scan_observation(layout, ranges, 0.0, increment, 12.0, (1.0, 0.0), 0.0)
    assert obs.shape == (layout.obs_dim,) and obs[0] == pytest.approx(0.2, abs=2e-3)


def test_the_layout_an_export_carries_is_taken_as_it_is():
    """Seen in a walk: the ``navbench.layout`` metadata of an ONNX file (a dict, or its JSON)
    could not be given to scan_observation: only drive.py's own copy read it."""
    import json

    from navbench.deploy.layout import ObservationLayout

    layout = _layout()
    carried = json.loads(json.dumps(layout.describe()))  # as the file holds it
    assert ObservationLayout.from_metadata(carried) == layout
    assert ObservationLayout.from_metadata(json.dumps(carried)) == layout
    scan = 1.0 + np.abs(np.sin(np.deg2rad(np.arange(360))))
    args = (scan, -math.pi, math.pi / 180, 12.0, (3.0, 1.0), 0.5)
    np.testing.assert_array_equal(scan_observation(carried, *args), scan_observation(layout, *args))
    less = {k: v for k, v in carried.items() if k != "sensor_range_m"}
    with pytest.raises(ValueError, match=r"^layout: no sensor_range_m"):
        ObservationLayout.from_metadata(less)


def test_a_full_circle_scan_may_start_anywhere():
    """A 360-degree scanner from 0 to 2 pi (TurtleBot3's LDS) reads the rays behind 0 rad on
    the far end of its scan."""
    layout = _layout()
    angles = np.deg2rad(np.arange(360))
    ranges = 1.0 + np.abs(np.sin(angles))  # a different reading at every beam
    from_zero = scan_observation(layout, ranges, 0.0, math.pi / 180, 12.0, (1.0, 0.0), 0.0)
    shifted = np.roll(ranges, 180)  # the same scan written from -pi
    from_minus_pi = scan_observation(layout, shifted, -math.pi, math.pi / 180, 12.0, (1, 0), 0)
    np.testing.assert_array_equal(from_zero, from_minus_pi)
    assert from_zero[0] == pytest.approx(2.0 / 10.0)  # -90 degrees is beam 270: 1 + 1


def test_a_partial_scan_whose_angles_are_written_past_pi_still_covers_its_rays():
    """A 270-degree scan from -100 degrees may be written from 260 degrees (its driver counts
    angles from 0 to 2 pi): the rays from -90 degrees read the same beams either way, and a
    ray more than half a beam outside it is still refused."""
    layout = _layout()
    ranges = 1.0 + np.abs(np.sin(np.deg2rad(np.arange(271))))  # a different reading per beam
    step = math.pi / 180
    from_minus = scan_observation(layout, ranges, np.deg2rad(-100), step, 12.0, (1, 0), 0)
    from_past_pi = scan_observation(layout, ranges, np.deg2rad(260), step, 12.0, (1, 0), 0)
    np.testing.assert_array_equal(from_minus, from_past_pi)
    assert from_minus[0] == pytest.approx((1.0 + math.sin(np.deg2rad(10))) / 10.0)
    with pytest.raises(ValueError, match=r"^angle_min, angle_increment: the scan covers"):
        scan_observation(layout, ranges[:180], np.deg2rad(-89), step, 12.0, (1, 0), 0)


def test_non_finite_inputs_are_named():
    layout = _layout()
    scan = np.ones(181)
    for field, kwargs in (
        ("range_max", {"range_max": math.nan}),
        ("angle_min", {"angle_min": math.nan}),
        ("angle_increment", {"angle_increment": math.inf}),
        ("range_min", {"range_min": math.nan}),
        ("speed", {"speed": math.nan}),
        ("goal_xy", {"goal_xy": (math.inf, 0.0)}),
        ("range_max", {"range_max": None}),  # a walk's: a TypeError from math.isfinite
        ("angle_min", {"angle_min": "0"}),
        ("speed", {"speed": None}),
    ):
        args = {"angle_min": -math.pi / 2, "angle_increment": math.pi / 180, "range_max": 12.0}
        args |= {"goal_xy": (1.0, 0.0), "speed": 0.0, **kwargs}
        with pytest.raises(ValueError, match=f"^{field}: must be (a )?finite"):
            scan_observation(layout, scan, **args)
    text = ["1.0"] * 180 + ["a"]  # a walk's: "could not convert string to float: 'a'"
    with pytest.raises(ValueError, match=r"^ranges: expected numbers \(m\), got \['1.0'"):
        scan_observation(layout, text, -math.pi / 2, math.pi / 180, 12.0, (1.0, 0.0), 0.0)


def test_a_laserscans_float32_fields_are_taken_as_the_driver_meant_them():
    """LaserScan holds angle_increment and range_max as float32: TurtleBot3's 360 beams of
    2 pi / 360 add up to just under 2 pi, and a range_max of 5.6 arrives as 5.5999999."""
    layout = _layout()
    increment = float(np.float32(2 * math.pi / 360))
    angles = increment * np.arange(360)
    ranges = 1.0 + np.abs(np.sin(angles))
    obs = scan_observation(layout, ranges, 0.0, increment, 12.0, (1.0, 0.0), 0.0)
    assert obs[0] == pytest.approx(2.0 / 10.0, abs=1e-3)  # -90 degrees: beam 270, the far end
    # trained with env.sensor_range=5.6 (a Hokuyo URG-04LX's), scanned at 5.6 in float32
    urg = replace(layout, sensor_range_m=5.6)
    range_max = float(np.float32(5.6))
    assert range_max < 5.6
    obs = scan_observation(urg, ranges, 0.0, increment, range_max, (1.0, 0.0), 0.0)
    assert obs[0] == pytest.approx(2.0 / 5.6, abs=1e-3)
    with pytest.raises(ValueError, match=r"^range_max: 5.59 m is below"):
        scan_observation(urg, ranges, 0.0, increment, 5.59, (1.0, 0.0), 0.0)
