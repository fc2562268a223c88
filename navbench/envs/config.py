"""Parameters of IndoorNav-v0: every number of the environment contract, validated.

Both dataclasses are frozen; a bad value raises ``ValueError`` whose message starts with the
parameter's name and says what is allowed. Each field is declared once (:func:`param`: default,
description, bounds); the run spec's ``env:`` section is made from these declarations.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import MISSING, asdict, dataclass, field, fields
from typing import Any, Literal

ActionFault = Literal["none", "delay", "runaway"]
ACTION_FAULTS: tuple[str, ...] = ("none", "delay", "runaway")


def _require(ok: bool, name: str, message: str) -> None:
    if not ok:
        raise ValueError(f"{name}: {message}")


def _numbers(value: Any) -> tuple[Any, ...]:
    """``value``'s entries as a tuple, or () for a value that has none (None, a number)."""
    try:
        return tuple(value)
    except TypeError:
        return ()


def param(default: Any, description: str, **bounds: float) -> Any:
    """A parameter, declared once: its default, what it is (with its unit) and its bounds
    (``gt``, ``ge``, ``le``), which the checks below and the run spec's ``env:`` section
    (:mod:`navbench.spec.sections`: schema, errors) both read."""
    return field(default=default, metadata={"description": description, **bounds})


@dataclass(frozen=True)
class RewardConfig:
    """Weights of navbench's shaped reward (see :mod:`navbench.envs.indoor` for the terms).

    Attributes:
        progress: reward per metre of distance to the goal gained in a step.
        proximity: weight of the proximity penalty, ``-proximity * (1 - c / proximity_distance)``
            while the clearance ``c`` (robot surface to the nearest obstacle or wall surface) is
            below ``proximity_distance``.
        proximity_distance: clearance (m) under which the proximity penalty starts.
        success: bonus on reaching the goal.
        collision: penalty (a positive number, subtracted) on contact.
        time: cost (a positive number, subtracted) paid every step.
    """

    progress: float = param(1.0, "reward per metre gained toward the goal", ge=0)
    proximity: float = param(0.5, "weight of the near-obstacle penalty", ge=0)
    proximity_distance: float = param(1.0, "clearance (m) under which the penalty starts", gt=0)
    success: float = param(100.0, "bonus on reaching the goal", ge=0)
    collision: float = param(100.0, "penalty on contact", ge=0)
    time: float = param(0.05, "cost paid every step", ge=0)

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            _require(
                _non_negative(value),
                f"reward.{f.name}",
                f"must be a finite number >= 0, got {value!r}",
            )
        _require(
            self.proximity_distance > 0,
            "reward.proximity_distance",
            f"must be > 0, got {self.proximity_distance!r}",
        )


@dataclass(frozen=True)
class IndoorNavConfig:
    """The environment contract's parameters (defaults = the contract's numbers).

    Units: metres, seconds, radians. ``n_obstacles`` is an int or an inclusive ``(low, high)``
    range drawn uniformly per episode.
    """

    arena_size: tuple[float, float] = param((60.0, 60.0), "arena width, height (m)")
    obstacle_radius: float = param(1.0, "cylinder radius (m)", gt=0)
    lattice_pitch: float = param(3.0, "obstacle lattice pitch (m)", gt=0)
    n_obstacles: int | tuple[int, int] = param(
        150, "cylinders per episode: a count, or a [low, high] range drawn per episode"
    )
    robot_radius: float = param(0.25, "robot disc radius (m)", gt=0)
    max_speed: float = param(2.0, "top speed (m/s)", gt=0)
    dt: float = param(1.0, "time step (s)", gt=0)
    max_accel: float = param(
        1.0, "acceleration at |a0| = 1 (m/s^2): a step changes the speed by a0 * max_accel * dt",
        gt=0,
    )  # fmt: skip
    max_turn: float = param(math.pi / 4, "heading change per step at |a1| = 1 (rad)", gt=0)
    spawn_clearance: float = param(0.5, "spare clearance at start/goal (m)", ge=0)
    min_start_goal_distance: float = param(50.0, "least start-goal distance (m)", ge=0)
    goal_tolerance: float = param(1.0, "success radius (m)", gt=0)
    max_steps: int = param(300, "time limit (steps)", ge=1)
    n_rays: int = param(12, "range sensors over the front half-plane", ge=2)
    sensor_range: float = param(10.0, "sensor range (m)", gt=0)
    sensor_noise_std: float = param(0.0, "Gaussian noise on the normalised readings", ge=0)
    action_fault: ActionFault = param("none", "actuation fault mode")  # noqa: RUF009 (a field)
    action_fault_prob: float = param(0.0, "per-step probability of the fault", ge=0, le=1)
    reward: RewardConfig = field(
        default_factory=RewardConfig, metadata={"description": "the shaped reward's weights"}
    )

    def __post_init__(self) -> None:
        if isinstance(self.reward, dict):
            object.__setattr__(self, "reward", RewardConfig(**self.reward))
        _require(
            isinstance(self.reward, RewardConfig), "reward", "must be a RewardConfig or a dict"
        )
        size = _numbers(self.arena_size)
        _require(
            len(size) == 2 and all(_positive(v) for v in size),
            "arena_size",
            f"must be two numbers > 0 (width, height in m), got {self.arena_size!r}",
        )
        object.__setattr__(self, "arena_size", (float(size[0]), float(size[1])))
        for f in fields(self):  # the bounds each number declares
            if f.type != "float":
                continue
            value = getattr(self, f.name)
            if f.metadata.get("gt") == 0:
                _require(_positive(value), f.name, f"must be a finite number > 0, got {value!r}")
            elif f.metadata.get("ge") == 0 and f.name != "action_fault_prob":
                message = f"must be a finite number >= 0, got {value!r}"
                _require(_non_negative(value), f.name, message)
        _require(
            _is_int(self.max_steps) and self.max_steps >= 1,
            "max_steps",
            f"must be an integer >= 1, got {self.max_steps!r}",
        )
        _require(
            _is_int(self.n_rays) and self.n_rays >= 2,
            "n_rays",
            f"must be an integer >= 2, got {self.n_rays!r}",
        )
        _require(
            self.action_fault in ACTION_FAULTS,
            "action_fault",
            f"must be one of {', '.join(ACTION_FAULTS)}, got {self.action_fault!r}",
        )
        _require(
            _non_negative(self.action_fault_prob) and self.action_fault_prob <= 1.0,
            "action_fault_prob",
            f"must be a probability in [0, 1], got {self.action_fault_prob!r}",
        )
        self._check_obstacle_count()
        width, height = self.arena_size
        margin = self.robot_radius + self.spawn_clearance
        reach = math.hypot(width - 2 * margin, height - 2 * margin)
        _require(
            self.min_start_goal_distance < reach,
            "min_start_goal_distance",
            f"{self.min_start_goal_distance} m cannot fit in a {width:g}x{height:g} m arena "
            f"(the farthest two spawn points are {reach:.1f} m apart)",
        )

    def _check_obstacle_count(self) -> None:
        count = self.n_obstacles
        if isinstance(count, (list, tuple)):
            _require(
                len(count) == 2 and all(_is_int(c) for c in count) and 0 <= count[0] <= count[1],
                "n_obstacles",
                f"a range must be two integers (low, high) with 0 <= low <= high, got {count!r}",
            )
            object.__setattr__(self, "n_obstacles", (int(count[0]), int(count[1])))
            high = int(count[1])
        else:
            _require(
                _is_int(count) and count >= 0,
                "n_obstacles",
                f"must be an integer >= 0 or a (low, high) range, got {count!r}",
            )
            object.__setattr__(self, "n_obstacles", int(count))
            high = int(count)
        _require(
            high <= self.n_sites,
            "n_obstacles",
            f"{high} exceeds the {self.n_sites} lattice sites of a {self.arena_size[0]:g}x"
            f"{self.arena_size[1]:g} m arena at pitch {self.lattice_pitch:g} m; "
            f"use at most {self.n_sites}",
        )

    @property
    def sites_per_axis(self) -> tuple[int, int]:
        """Lattice sites along x and y: sites sit at ``pitch/2 + k*pitch`` inside the arena."""
        return (
            int(self.arena_size[0] // self.lattice_pitch),
            int(self.arena_size[1] // self.lattice_pitch),
        )

    @property
    def n_sites(self) -> int:
        """Number of lattice sites where a cylinder can be placed."""
        nx, ny = self.sites_per_axis
        return nx * ny

    @property
    def arena_diagonal(self) -> float:
        """Length (m) of the arena's diagonal, the normaliser of the goal distance."""
        return math.hypot(*self.arena_size)

    @property
    def goal_scale(self) -> float:
        """The distance (m) the observation's goal range is divided by: the arena's diagonal."""
        return self.arena_diagonal

    @property
    def ray_angles(self) -> tuple[float, ...]:
        """Sensor ray angles (rad, relative to the heading), evenly over [-pi/2, pi/2]."""
        n = self.n_rays
        return tuple(-math.pi / 2 + math.pi * i / (n - 1) for i in range(n))

    def to_dict(self) -> dict[str, Any]:
        """The parameters as plain Python values (for logging and specs)."""
        return asdict(self)


def own_defaults(config_class: type[Any]) -> dict[str, Any]:
    """The defaults a world's parameter dataclass declares in place of IndoorNav's, by field
    (the map world: a delivery robot's speed, time step, ...): what a run spec that leaves
    those fields out gives that world."""
    base = IndoorNavConfig.__dataclass_fields__
    out = {}
    for key, own in config_class.__dataclass_fields__.items():
        if key not in base or (own.default, own.default_factory) == (
            base[key].default,
            base[key].default_factory,
        ):
            continue
        out[key] = own.default if own.default_factory is MISSING else own.default_factory()
    return out


def _is_number(value: Any) -> bool:
    return (
        isinstance(value, numbers.Real)
        and not isinstance(value, bool)
        and math.isfinite(float(value))
    )


def _positive(value: Any) -> bool:
    return _is_number(value) and value > 0


def _non_negative(value: Any) -> bool:
    return _is_number(value) and value >= 0


def _is_int(value: Any) -> bool:
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)
