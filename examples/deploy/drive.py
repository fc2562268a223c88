"""Drive with a navbench policy exported to ONNX, using onnxruntime and numpy only (no torch,
no navbench): what a robot's controller runs.

    navbench export examples/paper/policies/td3_seed0.pt --out td3.onnx
    python examples/deploy/scenario.py --seed 1000000000 --out scenario.json   # needs navbench
    python examples/deploy/drive.py td3.onnx scenario.json

The loop is a robot's: a laser scan, the goal in the robot's frame and its speed make the
observation (``observation``, as navbench.deploy.scan_observation makes it); the model gives
the action; the action is a speed and a turn over one step (``command``). Here the scan comes
from a small simulation of navbench's lattice room (``LatticeRoom``: the same geometry and
kinematics, in numpy), so the drive can be checked against ``navbench evaluate`` on the same
scenario. On a robot, a ROS 2 node does the same in its scan callback (docs/how-to/export.md, "From
benchmark to robot").
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import dataclass

import numpy as np
import onnxruntime

#: The world this script simulates.
ROOM = "navbench/IndoorNav-v0"
#: The policy's world parameters (its export's ``navbench.env_params``) a scenario's room
#: must have, by the scenario's field.
ROOM_FIELDS = {
    "arena_size": "arena_size_m", "obstacle_radius": "obstacle_radius_m",
    "robot_radius": "robot_radius_m", "goal_tolerance": "goal_tolerance_m",
    "max_steps": "max_steps",
}  # fmt: skip
#: What a scenario file (examples/deploy/scenario.py) holds.
SCENARIO_KEYS = (
    "arena_size_m", "obstacles_m", "obstacle_radius_m", "robot_radius_m", "start_m",
    "heading_rad", "goal_m", "goal_tolerance_m", "max_steps",
)  # fmt: skip
#: Each scenario field's shape (-1: any length; ``obstacles_m`` holds ``[x, y]`` pairs).
SCENARIO_SHAPES = {
    "arena_size_m": (2,), "obstacles_m": (-1, 2), "obstacle_radius_m": (), "robot_radius_m": (),
    "start_m": (2,), "heading_rad": (), "goal_m": (2,), "goal_tolerance_m": (), "max_steps": (),
}  # fmt: skip


class OnnxPolicy:
    """An exported navbench policy: ``act(obs)`` for observations ``(batch, obs_dim)``, and
    ``layout``, the observation layout and action limits the file carries (physical units)."""

    def __init__(self, path: str) -> None:
        try:
            self.session = onnxruntime.InferenceSession(path, providers=["CPUExecutionProvider"])
        except Exception as error:  # onnxruntime's own kinds: NoSuchFile, InvalidProtobuf, ...
            raise SystemExit(
                f"{path}: cannot be loaded as an ONNX model ({type(error).__name__}); give a "
                "file made by navbench export --format onnx"
            ) from None
        meta = self.session.get_modelmeta().custom_metadata_map
        if "navbench.layout" not in meta:
            raise SystemExit(f"{path}: not a navbench export (no navbench.layout metadata)")
        world = meta.get("navbench.env", ROOM)
        if world != ROOM:
            raise SystemExit(
                f"{path}: a policy of {world}; this script simulates {ROOM}'s lattice room only"
            )
        self.layout = json.loads(meta["navbench.layout"])
        self.env_params = json.loads(meta.get("navbench.env_params") or "{}")

    def check_room(self, scenario: dict, name: str) -> None:
        """``SystemExit`` naming the first field where the scenario's room is not the one the
        policy was trained in (its size, time limit, robot), with the fix."""
        for key, field in ROOM_FIELDS.items():
            trained, given = self.env_params.get(key), scenario[field]
            if trained is not None and not np.allclose(trained, given):
                raise SystemExit(
                    f"{name}: {field} is {given}, the policy was trained with {key} {trained}; "
                    "make the scenario with scenario.py --policy POLICY.pt"
                )

    def act(self, obs: np.ndarray) -> np.ndarray:
        """Actions ``(batch, 2)`` in [-1, 1]."""
        return self.session.run(["action"], {"obs": np.asarray(obs, dtype=np.float32)})[0]


def observation(
    layout, ranges, angle_min, angle_increment, range_max, goal_xy, speed, range_min=0.0
):
    """The policy's observation from a scan (``sensor_msgs/LaserScan`` fields), the goal
    ``(x ahead, y left)`` in m and the speed in m/s, as navbench.deploy.scan_observation makes
    it: each ray reads the beam nearest its angle (a scan may start at any angle); +inf
    (no return) is the full range; -inf, NaN and readings below ``range_min`` are 0 m (REP
    117)."""
    fields = {"angle_min": angle_min, "angle_increment": angle_increment, "range_min": range_min}
    fields |= {"range_max": range_max, "speed": speed, "goal_xy": goal_xy}
    for name, value in fields.items():
        if not np.isfinite(np.asarray(value, dtype=np.float64)).all():
            raise ValueError(f"{name}: must be finite, got {value!r}")
    if not angle_increment > 0:
        raise ValueError(f"angle_increment: must be > 0 (rad), got {angle_increment}")
    ranges = np.asarray(ranges, dtype=np.float64)
    if ranges.ndim != 1 or ranges.size == 0:
        raise ValueError(f"ranges: expected one scan of readings, got shape {ranges.shape}")
    if (len(ranges) - 1) * angle_increment > 2 * math.pi * (1 + 1e-3):  # first beam to last
        raise ValueError("angle_increment: the beams span more than a turn (angles are in rad)")
    if angle_increment > np.min(np.diff(sorted(layout["ray_angles_rad"]))) * 1.05:
        raise ValueError("angle_increment: beams wider apart than the policy's rays")
    if range_min > range_max:
        raise ValueError(f"range_min: {range_min} m is above range_max ({range_max} m)")
    sensor = layout["sensor_range_m"]
    if range_max < sensor * (1 - 1e-6):  # LaserScan's fields are float32
        raise ValueError(f"range_max: {range_max} m is below the policy's {sensor} m")
    # each ray's angle past angle_min, counter-clockwise, from half a beam before it
    half = angle_increment / 2
    offset = np.mod(np.asarray(layout["ray_angles_rad"]) - angle_min + half, 2 * math.pi) - half
    beams = np.rint(offset / angle_increment).astype(int)
    if len(ranges) * angle_increment >= 2 * math.pi - half:  # a full circle
        beams = np.mod(beams, len(ranges))
    if beams.min() < 0 or beams.max() >= len(ranges):
        raise ValueError("angle_min, angle_increment: the scan does not cover the policy's rays")
    read = ranges[beams]
    read = np.where(np.isposinf(read), sensor, read)
    read = np.where(np.isfinite(read) & (read >= range_min), read, 0.0)
    if np.shape(goal_xy) != (2,):
        raise ValueError(f"goal_xy: expected two numbers (m: x ahead, y left), got {goal_xy!r}")
    gx, gy = goal_xy
    dist = math.hypot(gx, gy)
    sin_b, cos_b = (gy / dist, gx / dist) if dist > 0 else (0.0, 1.0)
    tail = [min(dist / layout["goal_scale_m"], 1.0), sin_b, cos_b, speed / layout["max_speed_mps"]]
    tail = np.clip(tail, [0.0, -1.0, -1.0, 0.0], 1.0)
    return np.concatenate([np.minimum(read, sensor) / sensor, tail]).astype(np.float32)


def command(layout, action, speed):
    """What the action asks of the robot over one step: ``(speed m/s, turn rad)``; a ROS node
    publishes ``cmd_vel`` with that speed and ``turn / dt_s`` rad/s."""
    a = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
    new_speed = speed + a[0] * layout["max_accel_mps2"] * layout["dt_s"]
    return float(np.clip(new_speed, 0.0, layout["max_speed_mps"])), float(
        a[1] * layout["max_turn_rad"]
    )


def _circle_entry(ox, oy, dx, dy, cx, cy, radius):
    """Distance along the unit direction (dx, dy) to the first point within ``radius`` of each
    centre (0 inside, inf never)."""
    ocx, ocy = cx - ox, cy - oy
    b = ocx * dx + ocy * dy
    c = ocx * ocx + ocy * ocy - radius * radius
    disc = b * b - c
    t = b - np.sqrt(np.maximum(disc, 0.0))
    return np.where(c <= 0.0, 0.0, np.where((disc >= 0.0) & (b >= 0.0), t, np.inf))


def _box_exit(ox, oy, dx, dy, x_min, x_max, y_min, y_max):
    """Distance along (dx, dy) from inside the box to its boundary."""
    with np.errstate(divide="ignore", invalid="ignore"):
        tx = np.fmax((x_max - ox) / dx, (x_min - ox) / dx)
        ty = np.fmax((y_max - oy) / dy, (y_min - oy) / dy)
    return np.maximum(np.minimum(tx, ty), 0.0)


@dataclass
class LatticeRoom:
    """navbench's lattice room of one scenario (``scenario.json``): cylinders in a walled
    square, a robot disc that turns, then drives straight, stopping at its first contact."""

    scenario: dict

    def __post_init__(self) -> None:
        s = self.scenario
        self.width, self.height = s["arena_size_m"]
        self.centres = np.asarray(s["obstacles_m"], dtype=np.float64).reshape(-1, 2)

    def scan(self, x, y, heading, count):
        """A full-circle scan of ``count`` beams from the robot's centre: ``(ranges,
        angle_min, increment)``."""
        increment = 2 * math.pi / count
        angles = -math.pi + increment * np.arange(count)
        dx, dy = np.cos(heading + angles), np.sin(heading + angles)
        cyl = _circle_entry(
            x,
            y,
            dx[:, None],
            dy[:, None],
            self.centres[:, 0],
            self.centres[:, 1],
            self.scenario["obstacle_radius_m"],
        )
        walls = _box_exit(x, y, dx, dy, 0.0, self.width, 0.0, self.height)
        return np.minimum(cyl.min(axis=1, initial=np.inf), walls), -math.pi, increment

    def step(self, x, y, heading, speed, turn, dt):
        """Turn, then drive ``speed * dt``; returns the new pose and speed and whether the step
        reached the goal or touched something (the goal first wins a tie)."""
        s, r = self.scenario, self.scenario["robot_radius_m"]
        heading = (heading + turn + math.pi) % (2 * math.pi) - math.pi
        ux, uy, length = math.cos(heading), math.sin(heading), speed * dt
        grown = s["obstacle_radius_m"] + r  # the disc against a cylinder: a point against R + r
        cyl = _circle_entry(x, y, ux, uy, self.centres[:, 0], self.centres[:, 1], grown)
        walls = _box_exit(x, y, ux, uy, r, self.width - r, r, self.height - r)
        contact = float(min(np.min(cyl, initial=np.inf), walls))
        gx, gy = s["goal_m"]
        reach = float(_circle_entry(x, y, ux, uy, gx, gy, s["goal_tolerance_m"]))
        success = reach <= length and reach <= contact
        collision = contact <= length and not success
        travel = min(length, contact)
        return (
            x + travel * ux,
            y + travel * uy,
            heading,
            0.0 if collision else speed,
            success,
            collision,
        )


def drive(policy: OnnxPolicy, scenario: dict) -> dict:
    """One episode of ``scenario`` with ``policy``: outcome (success, collision, timeout),
    steps and the path (m)."""
    layout, room = policy.layout, LatticeRoom(scenario)
    (x, y), heading, speed = scenario["start_m"], scenario["heading_rad"], 0.0
    path = [(x, y)]
    # a dense scan whose beams include the policy's ray angles (a real scanner's need not)
    beams = 2 * (len(layout["ray_angles_rad"]) - 1) * 32
    for step in range(1, scenario["max_steps"] + 1):
        ranges, angle_min, increment = room.scan(x, y, heading, beams)
        gx, gy = scenario["goal_m"][0] - x, scenario["goal_m"][1] - y
        c, s = math.cos(heading), math.sin(heading)
        obs = observation(
            layout,
            ranges,
            angle_min,
            increment,
            layout["sensor_range_m"],
            (c * gx + s * gy, -s * gx + c * gy),
            speed,
        )
        speed, turn = command(layout, policy.act(obs[None, :])[0], speed)
        x, y, heading, speed, success, collision = room.step(
            x, y, heading, speed, turn, layout["dt_s"]
        )
        path.append((x, y))
        if success or collision:
            return {"outcome": "success" if success else "collision", "steps": step, "path": path}
    return {"outcome": "timeout", "steps": scenario["max_steps"], "path": path}


def check_numbers(scenario: dict, name: str) -> None:
    """``SystemExit`` naming the first field of ``scenario`` that is not finite numbers of its
    shape (:data:`SCENARIO_SHAPES`)."""
    for key, shape in SCENARIO_SHAPES.items():
        try:  # numbers only: numpy would read "300" or True as one
            values = None if _has_non_number(scenario[key]) else np.asarray(scenario[key], float)
        except (TypeError, ValueError):
            values = None
        if values is not None and shape == (-1, 2) and values.size == 0:
            continue  # an empty room
        fits = (
            values is not None
            and values.ndim == len(shape)
            and all(want in (-1, got) for want, got in zip(shape, values.shape, strict=True))
        )
        if not fits or not np.isfinite(values).all():
            what = "[x, y] pairs" if shape == (-1, 2) else "two numbers" if shape else "a number"
            raise SystemExit(
                f"{name}: {key} must be {what}, finite, got {scenario[key]!r} (make the "
                "scenario with examples/deploy/scenario.py)"
            )
    steps = scenario["max_steps"]
    if not isinstance(steps, int) or steps < 1:
        raise SystemExit(f"{name}: max_steps must be a whole number >= 1, got {steps!r}")


def _has_non_number(value) -> bool:
    """Whether ``value`` (a JSON value) holds anything but numbers: text, true/false, null."""
    if isinstance(value, list):
        return any(_has_non_number(item) for item in value)
    return isinstance(value, bool) or not isinstance(value, int | float)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=" ".join(__doc__.split("\n\n")[0].split()))
    parser.add_argument("model", help="an ONNX file made by navbench export")
    parser.add_argument("scenario", help="a scenario JSON (examples/deploy/scenario.py)")
    args = parser.parse_args(argv)
    try:
        with open(args.scenario, encoding="utf-8") as handle:
            scenario = json.load(handle)
    except (OSError, ValueError) as error:  # a missing file, not JSON, not text
        raise SystemExit(f"{args.scenario}: cannot read the scenario ({error})") from None
    missing = (
        [key for key in SCENARIO_KEYS if key not in scenario]
        if isinstance(scenario, dict)
        else ["all"]
    )
    if missing:
        raise SystemExit(
            f"{args.scenario}: not a scenario of examples/deploy/scenario.py (missing: "
            f"{', '.join(missing)})"
        )
    check_numbers(scenario, args.scenario)
    policy = OnnxPolicy(args.model)
    policy.check_room(scenario, args.scenario)
    result = drive(policy, scenario)
    print(
        json.dumps(
            {"seed": scenario.get("seed"), "outcome": result["outcome"], "steps": result["steps"]}
        )
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
