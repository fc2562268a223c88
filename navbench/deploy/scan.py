"""A 2-D laser scan, the goal and the speed as a navbench observation: what a robot's driver
feeds an exported policy (``sensor_msgs/LaserScan`` fields, the goal in the robot's frame).

Each of the world's rays reads the scan's beam nearest its angle (a dense scan, whose beams
include the ray angles, gives exactly the world's readings). The scan is taken to be in the
robot's frame, centred where navbench measures rays from (transform it first if the scanner
is mounted elsewhere). Readings follow ROS's REP 117: ``+inf`` (no return) is the sensor's
full range; ``-inf`` (too close), NaN (no valid return) and anything below ``range_min`` are
read as 0 m, an obstacle at the robot: a driver should stop rather than drive blind.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from navbench.deploy.layout import ObservationLayout

#: How much wider than the policy's rays a scan's beams may be apart (a ray then reads a beam
#: at most about half a beam from its angle; Gazebo's 360 beams over 2 pi / 359 beside rays a
#: degree apart).
SPACING_SLACK = 0.05
#: Relative slack in comparing a scan's ``range_max`` (float32 in ``sensor_msgs/LaserScan``:
#: 5.6 arrives as 5.5999999) with the policy's sensor range.
FLOAT32_TOLERANCE = 1e-6


def scan_observation(
    layout: ObservationLayout | Mapping[str, Any] | str | bytes,
    ranges: Sequence[float] | NDArray[Any],
    angle_min: float,
    angle_increment: float,
    range_max: float,
    goal_xy: tuple[float, float],
    speed: float,
    range_min: float = 0.0,
) -> NDArray[np.float32]:
    """The observation ``(layout.obs_dim,)`` of a scan (``ranges`` in m from ``angle_min``,
    ``angle_increment`` rad apart, counter-clockwise from the heading), the goal at
    ``goal_xy`` (m; x ahead, y to the left) and the robot's ``speed`` (m/s; the observation
    clips it to [0, max_speed], as the goal range to at most 1). ``layout``: the policy's
    :class:`ObservationLayout`, or the ``navbench.layout`` metadata its export carries (a
    mapping, its JSON, or the bytes a TorchScript file's ``_extra_files`` give).
    ``ValueError`` naming the field when the scan does not cover the world's rays, reaches
    less far than its sensor (``range_max`` below ``layout.sensor_range_m``: a free beam would
    read as farther than the scanner can see), spans more than a turn (angles in degrees?),
    has beams farther apart than the policy's rays, or ``range_min`` above ``range_max``."""
    if not isinstance(layout, ObservationLayout):
        layout = ObservationLayout.from_metadata(layout)
    ranges = _checked_scan(layout, ranges, angle_min, angle_increment, range_max, range_min)
    if np.shape(goal_xy) != (2,):
        raise ValueError(f"goal_xy: expected two numbers (m: x ahead, y left), got {goal_xy!r}")
    if not np.isfinite(np.asarray(goal_xy, np.float64)).all():
        raise ValueError(f"goal_xy: must be finite, got {goal_xy!r}")
    if not _finite_number(speed):
        raise ValueError(f"speed: must be a finite number, got {speed!r}")
    beams = _nearest_beams(layout, ranges.size, angle_min, angle_increment)
    read = ranges[beams]
    read = np.where(np.isposinf(read), layout.sensor_range_m, read)
    read = np.where(np.isfinite(read) & (read >= range_min), read, 0.0)
    readings = np.minimum(read, layout.sensor_range_m) / layout.sensor_range_m
    gx, gy = float(goal_xy[0]), float(goal_xy[1])
    dist = math.hypot(gx, gy)
    sin_b, cos_b = (gy / dist, gx / dist) if dist > 0 else (0.0, 1.0)
    tail = [min(dist / layout.goal_scale_m, 1.0), sin_b, cos_b, speed / layout.max_speed_mps]
    obs = np.concatenate([readings, np.clip(tail, [0.0, -1.0, -1.0, 0.0], 1.0)])
    return obs.astype(np.float32)


def _finite_number(value: Any) -> bool:
    """Whether ``value`` is a finite real number (not text, not None)."""
    try:
        return math.isfinite(value)
    except TypeError:
        return False


def _checked_scan(
    layout: ObservationLayout,
    ranges: Sequence[float] | NDArray[Any],
    angle_min: float,
    angle_increment: float,
    range_max: float,
    range_min: float,
) -> NDArray[np.float64]:
    """The scan's readings as float64, once its fields make a scan the policy can read
    (see :func:`scan_observation`); ``ValueError`` naming the first field that does not."""
    fields = {"angle_min": angle_min, "angle_increment": angle_increment, "range_min": range_min}
    for name, value in (fields | {"range_max": range_max}).items():
        if not _finite_number(value):
            raise ValueError(f"{name}: must be a finite number, got {value!r}")
    try:
        read = np.asarray(ranges, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"ranges: expected numbers (m), got {ranges!r:.80}") from None
    if read.ndim != 1 or read.size == 0:
        raise ValueError(f"ranges: expected one scan of readings, got shape {read.shape}")
    if not angle_increment > 0:
        raise ValueError(
            f"angle_increment: must be > 0 (rad), got {angle_increment}; for a clockwise "
            "scan reverse ranges and give its last angle as angle_min"
        )
    span = (read.size - 1) * angle_increment  # first beam to last (a full circle's n - 1 gaps
    if span > 2.0 * math.pi * (1 + 1e-3):  # or n: Gazebo's and some drivers' 2 pi / (n - 1))
        raise ValueError(
            f"angle_increment: {read.size} beams {angle_increment:g} rad apart span {span:.3f}"
            " rad, more than a turn (6.283); angles are in radians (ROS's LaserScan's are)"
        )
    spacing = float(np.min(np.diff(sorted(layout.ray_angles_rad)), initial=math.inf))
    if angle_increment > spacing * (1 + SPACING_SLACK):
        raise ValueError(
            f"angle_increment: beams {angle_increment:.4f} rad apart, wider than the policy's"
            f" rays ({spacing:.4f} rad apart): rays would read beams far from their angles;"
            " use a denser scan"
        )
    if range_min > range_max:
        raise ValueError(f"range_min: {range_min:g} m is above range_max ({range_max:g} m)")
    if range_max < layout.sensor_range_m * (1 - FLOAT32_TOLERANCE):
        raise ValueError(
            f"range_max: {range_max:g} m is below the policy's sensor range "
            f"{layout.sensor_range_m:g} m; train with env.sensor_range={range_max:g}"
        )
    return read


def _nearest_beams(
    layout: ObservationLayout, count: int, angle_min: float, angle_increment: float
) -> NDArray[np.int64]:
    """The index of the beam nearest each ray angle; ``ValueError`` when a ray lies more than
    half a beam outside the scan."""
    angles = np.asarray(layout.ray_angles_rad)
    # each ray's angle past angle_min, counter-clockwise, in [-half a beam, 2 pi - half a
    # beam): a scan may start anywhere (0 to 2 pi, say, or a 270-degree one across the back)
    half = angle_increment / 2
    offset = np.mod(angles - angle_min + half, 2.0 * math.pi) - half
    # LaserScan's fields are float32: 360 beams of 2 pi / 360 add up to just under 2 pi
    full_circle = count * angle_increment >= 2.0 * math.pi - half
    beams = np.rint(offset / angle_increment).astype(np.int64)
    if full_circle:
        beams = np.mod(beams, count)
    outside = (beams < 0) | (beams >= count)
    if outside.any():
        angle_max = angle_min + angle_increment * (count - 1)
        raise ValueError(
            f"angle_min, angle_increment: the scan covers {angle_min:.3f} to {angle_max:.3f} "
            f"rad, the policy's rays {angles.min():.3f} to {angles.max():.3f} rad (the one at "
            f"{angles[outside][0]:.3f} is outside it); use a scan that covers them"
        )
    return beams
