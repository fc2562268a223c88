"""Parameters of IndoorNavMap-v0: IndoorNav's robot, sensors, reward, faults and pedestrians,
on one or more occupancy-grid maps, with defaults for an indoor delivery robot.

Every parameter of :class:`~navbench.envs.dynamic.DynamicNavConfig` keeps its meaning and
declaration; the map world changes the defaults that suit a building rather than the paper's
60 m room (why each value: ``docs/environment.md``, "The map world's defaults") and adds
``map``, ``stations`` and ``goal_distance_scale``. ``arena_size`` is the map's (the largest
width and height of the maps given) and ``n_obstacles`` is 0: a map's obstacles are its walls.
"""

from __future__ import annotations

import difflib
import functools
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from navbench.envs.config import IndoorNavConfig, RewardConfig, _require, param
from navbench.envs.dynamic import DynamicNavConfig
from navbench.envs.mapworld.launch_folder import located, searched
from navbench.envs.mapworld.occupancy import MapError, OccupancyMap, load_map
from navbench.envs.mapworld.scenarios import MapRoom, check_extent, map_room

#: The maps navbench ships (``navbench/data/maps/``), by the name a spec may give instead of
#: a path.
PACKAGED_MAPS = {
    "depot": "depot/depot.yaml",
    "willow": "willow/willow-full.yaml",
    "tb3-sandbox": "tb3-sandbox/tb3_sandbox.yaml",
}
MAPS_DIR = Path(__file__).resolve().parents[2] / "data" / "maps"


def _redefault(name: str, value: Any) -> Any:
    """IndoorNav's (or the pedestrians') declaration of ``name`` (description, bounds) with
    the map world's default ``value``."""
    declared = DynamicNavConfig.__dataclass_fields__[name]
    return field(default=value, metadata=declared.metadata)


def map_path(name: str) -> Path:
    """The YAML file a ``map`` entry names: a packaged map's name, or a path (relative to the
    working directory, or else to a loaded run's launch folder:
    :mod:`~navbench.envs.mapworld.launch_folder`)."""
    return MAPS_DIR / PACKAGED_MAPS[name] if name in PACKAGED_MAPS else located(name)


@functools.lru_cache(maxsize=32)
def _cached_map(path: str, version: tuple[str | float, ...]) -> OccupancyMap:
    del version  # part of the key: an edited file is read again
    return load_map(path)


def _version(path: Path) -> tuple[str | float, ...]:
    """The file's absolute path and the modification times (s) of a map YAML and of the image
    it names: editing either (a wall painted into the PGM, say) makes a new version, and the
    same relative name in another folder (copies keep their times) is another map."""
    import yaml

    stamps: list[str | float] = [str(path.resolve()), path.stat().st_mtime]
    try:
        image = yaml.safe_load(path.read_text())["image"]
        stamps.append((path.parent / image).stat().st_mtime)
    except (OSError, KeyError, TypeError, ValueError, yaml.YAMLError):
        pass  # load_map names what is wrong with the file
    return tuple(stamps)


def _located(name: str) -> tuple[str, tuple[str | float, ...]]:
    """The YAML file a ``map`` entry names and its version; ``MapError`` naming the entry
    and the fix when there is no such file."""
    path = map_path(name)
    if path.is_dir():
        inside = sorted(p.name for p in path.glob("*.y*ml"))
        saved = [f for f in inside if Path(f).stem == "map"] or inside  # ROS's name first
        hint = f"; its map: {Path(name) / saved[0]}" if len(saved) == 1 else ""
        raise MapError(f"{name}: a folder, not a map YAML{hint}")
    try:
        return str(path), _version(path)
    except OSError:
        known = ", ".join(PACKAGED_MAPS)
        folders = ", ".join(str(f) for f in searched())
        also = f" (looked in the working folder and the run's {folders})" if folders else ""
        nearest = _nearest(name)
        fix = f"did you mean {nearest}? (" if nearest else "give "
        raise MapError(
            f"{name}: no such map file{also}; {fix}a map YAML's path or a packaged map: {known}"
            + (")" if nearest else "")
        ) from None


def _nearest(name: str) -> str:
    """The packaged map or map YAML beside where ``name`` points (a sibling folder's
    ``map.yaml`` too) nearest ``name``: a likely typo's fix; "" where none is close."""
    path = Path(name)
    known = list(PACKAGED_MAPS)
    for folder in {path.parent, path.parent.parent}:
        if folder.is_dir():
            found = [*folder.glob("*.y*ml"), *folder.glob("*/map.y*ml")]
            known += [str(p) for p in found]
    close = difflib.get_close_matches(name, known, n=1, cutoff=0.6)
    return close[0] if close else ""


def occupancy_of(name: str) -> OccupancyMap:
    """The loaded map a ``map`` entry names (read once per version of its YAML and image);
    ``MapError`` naming the file and the fix when it cannot be read."""
    return _cached_map(*_located(name))


def room_of(
    name: str, robot_radius: float, spawn_clearance: float, stations: str | None = None
) -> MapRoom:
    """The room (where a robot fits) of the map a ``map`` entry names, with its stations
    (computed once per version of the map's files and of the stations file, and per robot);
    ``MapError`` naming the file and the fix when there is none."""
    stations_path = None if stations is None else map_path(stations)
    stamp = _stamp(stations_path) if stations_path is not None else None
    return _room(*_located(name), robot_radius, spawn_clearance, stations_path, stamp)


def _stamp(path: Path) -> tuple[str, float] | None:
    """A stations file's absolute path and modification time (s), as a map's version."""
    try:
        return str(path.resolve()), path.stat().st_mtime
    except OSError:
        return None  # map_room names the missing file


@functools.lru_cache(maxsize=32)
def _room(
    path: str,
    version: tuple[str | float, ...],
    robot_radius: float,
    spawn_clearance: float,
    stations: Path | None,
    stations_version: tuple[str, float] | None,
) -> MapRoom:
    del stations_version  # part of the key: an edited stations file is read again
    return map_room(_cached_map(path, version), robot_radius, spawn_clearance, stations)


def _delivery_reward() -> RewardConfig:
    return RewardConfig(proximity_distance=0.3)


@dataclass(frozen=True)
class MapNavConfig(DynamicNavConfig):
    """IndoorNav's parameters on occupancy-grid maps (units: m, s, rad).

    ``map`` is one map (a YAML path or a packaged map's name) or a list of them, one drawn
    uniformly per episode; ``stations`` an optional YAML file of named stops (with one map:
    episodes run between two of them).
    """

    arena_size: tuple[float, float] | None = param(  # type: ignore[assignment]
        None, "set from the map: its width, height (m); leave it out"
    )
    n_obstacles: int | tuple[int, int] = _redefault("n_obstacles", 0)
    robot_radius: float = _redefault("robot_radius", 0.25)
    max_speed: float = _redefault("max_speed", 1.0)
    dt: float = _redefault("dt", 0.5)
    max_accel: float = _redefault("max_accel", 1.0)
    max_turn: float = _redefault("max_turn", math.pi / 6)
    spawn_clearance: float = _redefault("spawn_clearance", 0.2)
    min_start_goal_distance: float = _redefault("min_start_goal_distance", 5.0)
    goal_tolerance: float = _redefault("goal_tolerance", 0.5)
    max_steps: int = _redefault("max_steps", 300)
    sensor_range: float = _redefault("sensor_range", 5.0)
    reward: RewardConfig = field(
        default_factory=_delivery_reward,
        metadata=IndoorNavConfig.__dataclass_fields__["reward"].metadata,
    )
    n_pedestrians: int = _redefault("n_pedestrians", 0)
    pedestrian_spawn_distance: float = _redefault("pedestrian_spawn_distance", 2.0)
    map: str | tuple[str, ...] = param(
        "depot", "map YAML file(s) (ROS map_server format) or packaged map names"
    )
    stations: str | None = param(None, "YAML file of named stops (name, x, y in m); one map only")
    goal_distance_scale: float = param(50.0, "distance (m) the goal range is divided by", gt=0)

    def __post_init__(self) -> None:
        names = (self.map,) if isinstance(self.map, str) else tuple(self.map)
        _require(
            len(names) >= 1 and all(isinstance(n, str) and n for n in names),
            "map",
            f"must be a map YAML path, a packaged map's name or a list of them, got {self.map!r}",
        )
        object.__setattr__(self, "map", names[0] if len(names) == 1 else names)
        _require(
            self.stations is None or len(names) == 1,
            "stations",
            "a stations file belongs to one map; give one map with it",
        )
        size = self._extent([occupancy_of(n) for n in names])
        self._check_rooms(names)
        given = self.arena_size
        _require(
            given is None or tuple(float(v) for v in given) == size,
            "arena_size",
            f"is the map's ({size[0]:g}x{size[1]:g} m) in the map world; leave it out",
        )
        object.__setattr__(self, "arena_size", size)
        _require(
            self.n_obstacles == 0,
            "n_obstacles",
            "the map world has no cylinders (its obstacles are the map's); leave it out",
        )
        super().__post_init__()

    def _check_rooms(self, names: tuple[str, ...]) -> None:
        """``MapError`` (naming the file and the fix) unless the robot fits on every map and,
        without stations, two points of each room lie ``min_start_goal_distance`` apart."""
        for name in names:
            room = room_of(name, self.robot_radius, self.spawn_clearance, self.stations)
            if not room.stations:
                check_extent(room, self.min_start_goal_distance)

    @staticmethod
    def _extent(maps: list[OccupancyMap]) -> tuple[float, float]:
        return (max(m.size_m[0] for m in maps), max(m.size_m[1] for m in maps))

    @property
    def maps(self) -> tuple[str, ...]:
        """The maps, as given (one or more)."""
        return (self.map,) if isinstance(self.map, str) else tuple(self.map)

    def occupancy(self, index: int) -> OccupancyMap:
        """The loaded map of index ``index`` in :attr:`maps`."""
        return occupancy_of(self.maps[index])

    @property
    def goal_scale(self) -> float:
        """The distance (m) the observation's goal range is divided by: the same on every map,
        so a policy trained on some maps reads others alike."""
        return self.goal_distance_scale
