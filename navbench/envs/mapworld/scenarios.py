"""Where episodes start and end on an occupancy-grid map: in free space where the robot fits,
in one connected region, at least a given distance apart, or between named stations.

The *room* of a map is where a robot of radius ``robot_radius`` plus ``spawn_clearance`` fits:
cells whose centre is at least that far (plus half a cell's diagonal, so every point of the cell
is) from every blocked square; of those, the largest 4-connected region. A start and a goal are
points of the room's cells whose exact clearance (:meth:`GridObstacles.clearance`) is at least
that margin, at least ``min_start_goal_distance`` apart in a straight line, which bounds the
path between them from below: a path is never shorter than the straight line.

Stations (a delivery round's stops) come from a YAML file: a list of ``{name, x, y}`` in the
map's frame (m). Each must lie in the room; an episode then runs between two of them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from navbench.envs.mapworld.grid_geometry import GridObstacles
from navbench.envs.mapworld.occupancy import MapError, OccupancyMap

#: Draws per episode before a map is called too tight for its distance (see :func:`draw`).
ATTEMPTS = 200


@dataclass(frozen=True)
class Station:
    """A named stop in the map's frame (m)."""

    name: str
    x: float
    y: float


@dataclass
class MapRoom:
    """The free space of one map where a robot fits, ready to draw starts and goals from."""

    occupancy: OccupancyMap
    obstacles: GridObstacles
    margin: float  # the clearance a start or goal needs (m)
    cells: NDArray[np.int64]  # (K, 2) rows and columns of the room's cells
    stations: tuple[Station, ...] = ()
    _free: dict[float, FreeSpace] = field(default_factory=dict, repr=False)

    @property
    def extent_m(self) -> float:
        """The diagonal of the room's bounding box (m): no two of its points are farther."""
        rows, cols = self.cells[:, 0], self.cells[:, 1]
        res = self.occupancy.resolution
        return math.hypot((cols.max() - cols.min() + 1) * res, (rows.max() - rows.min() + 1) * res)

    def free_space(self, keep_out: float) -> FreeSpace:
        """The robot centre's configuration space at the map's resolution: cell centres at
        least ``keep_out`` (m) from every blocked square (the distance between cell centres
        less half a cell: exact along the axes, up to 0.21 of a cell short diagonally), with
        its graph for the planner; computed once per ``keep_out``."""
        if keep_out not in self._free:
            from scipy import ndimage

            from navbench.envs.planning import grid_graph

            res, (ox, oy) = self.occupancy.resolution, self.occupancy.origin[:2]
            centre = ndimage.distance_transform_edt(~self.obstacles.padded)[1:-1, 1:-1] * res
            free = (centre - res / 2 >= keep_out).T  # indexed (x, y), as the planner does
            xs = ox + (np.arange(free.shape[0]) + 0.5) * res
            ys = oy + (np.arange(free.shape[1]) + 0.5) * res
            self._free[keep_out] = FreeSpace(free, xs, ys, res, grid_graph(free, res))
        return self._free[keep_out]


class FreeSpace(NamedTuple):
    """Where the robot's centre may be (``free[i, j]`` at cell centres ``xs[i], ys[j]``, m),
    the cells' spacing (m) and their graph (:func:`navbench.envs.planning.grid_graph`)."""

    free: NDArray[np.bool_]
    xs: NDArray[np.float64]
    ys: NDArray[np.float64]
    resolution: float
    graph: Any


def blocked_cells(occupancy: OccupancyMap) -> NDArray[np.bool_]:
    """Which cells a robot cannot be in: every cell that is not free (unknown is not
    drivable)."""
    return ~occupancy.free()


def map_room(
    occupancy: OccupancyMap,
    robot_radius: float,
    spawn_clearance: float,
    stations: Path | None = None,
) -> MapRoom:
    """The room of ``occupancy`` for a robot of ``robot_radius`` needing ``spawn_clearance``
    more (m) at its start and goal, with the stations of the ``stations`` file; ``MapError``
    naming the map (or stations file) when no robot fits or a station is outside the room."""
    from scipy import ndimage

    blocked = blocked_cells(occupancy)
    res = occupancy.resolution
    obstacles = GridObstacles(blocked, res, occupancy.origin[:2])
    margin = robot_radius + spawn_clearance
    padded = np.pad(~blocked, 1, constant_values=False)  # outside the grid is blocked
    centre_to_blocked = ndimage.distance_transform_edt(padded)[1:-1, 1:-1] * res
    # every point of a cell whose centre is d from a blocked centre is >= d - res sqrt(2) from
    # that square (each is within res / sqrt(2) of its centre)
    fits = centre_to_blocked - res * math.sqrt(2) >= margin
    labels, count = ndimage.label(fits)
    if count == 0:
        raise MapError(
            f"{occupancy.source}: no free space where a robot of radius {robot_radius:g} m with "
            f"{spawn_clearance:g} m to spare fits; use a smaller env.robot_radius or "
            "env.spawn_clearance"
        )
    sizes = np.bincount(labels.ravel())[1:]
    cells = np.argwhere(labels == 1 + int(np.argmax(sizes)))
    room = MapRoom(occupancy, obstacles, margin, cells)
    if stations is not None:
        room.stations = load_stations(stations, room)
    return room


def load_stations(path: Path, room: MapRoom) -> tuple[Station, ...]:
    """The stations listed in the YAML file at ``path``, each checked to lie in ``room`` with
    the clearance a start needs; ``MapError`` naming the file (and the station) otherwise."""
    import yaml

    try:
        data = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as error:
        raise MapError(f"{path}: cannot read the stations file ({error})") from None
    if not isinstance(data, list) or len(data) < 2:
        raise MapError(f"{path}: expected a list of at least two stations: - {{name, x, y}}")
    found = []
    for i, entry in enumerate(data):
        try:
            station = Station(str(entry["name"]), float(entry["x"]), float(entry["y"]))
        except (KeyError, TypeError, ValueError):
            raise MapError(f"{path}: station {i + 1}: expected name, x and y (m)") from None
        if not in_room(room, np.array([station.x]), np.array([station.y]))[0]:
            raise MapError(
                f"{path}: station {station.name!r} at ({station.x:g}, {station.y:g}) m is not in "
                f"the map's free space with {room.margin:g} m clearance; move it"
            )
        found.append(station)
    return tuple(found)


def in_room(room: MapRoom, x: NDArray[np.float64], y: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Whether points lie in a cell of the room with the clearance a start or goal needs."""
    row, col = room.obstacles.cell_of(x, y)
    inside = np.zeros(room.occupancy.grid.shape, dtype=bool)
    inside[room.cells[:, 0], room.cells[:, 1]] = True
    ok = (row >= 0) & (row < inside.shape[0]) & (col >= 0) & (col < inside.shape[1])
    ok[ok] = inside[row[ok], col[ok]]
    clear = room.obstacles.clearance(x, y, room.margin + 1.0) >= room.margin
    return ok & clear


def draw(room: MapRoom, rng: np.random.Generator, min_distance: float) -> dict[str, Any]:
    """One episode's ``start`` and ``goal`` (m, map frame) and the start ``heading`` (rad):
    two stations, or two points of the room at least ``min_distance`` apart; ``MapError`` when
    the room has no two points that far apart (or :data:`ATTEMPTS` draws find none)."""
    heading = rng.uniform(-math.pi, math.pi)
    if room.stations:
        i, j = rng.choice(len(room.stations), size=2, replace=False)
        a, b = room.stations[i], room.stations[j]
        return {"start": (a.x, a.y), "goal": (b.x, b.y), "heading": heading}
    if room.extent_m < min_distance:
        raise MapError(
            f"{room.occupancy.source}: no two points of its free space are "
            f"{min_distance:g} m apart (it spans {room.extent_m:.1f} m); use a smaller "
            "env.min_start_goal_distance"
        )
    res = room.occupancy.resolution
    for _ in range(ATTEMPTS):
        picks = room.cells[rng.integers(0, len(room.cells), size=2)]
        offsets = rng.random((2, 2))
        x = room.occupancy.origin[0] + (picks[:, 1] + offsets[:, 0]) * res
        y = room.occupancy.origin[1] + (picks[:, 0] + offsets[:, 1]) * res
        if math.hypot(x[1] - x[0], y[1] - y[0]) >= min_distance and in_room(room, x, y).all():
            return {"start": (x[0], y[0]), "goal": (x[1], y[1]), "heading": heading}
    raise MapError(
        f"{room.occupancy.source}: {ATTEMPTS} draws found no start and goal "
        f"{min_distance:g} m apart in its free space; use a smaller env.min_start_goal_distance"
    )
