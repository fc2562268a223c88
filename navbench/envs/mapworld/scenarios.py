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

import functools
import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from navbench.envs.mapworld import grid_kernels
from navbench.envs.mapworld.grid_geometry import GridObstacles
from navbench.envs.mapworld.occupancy import OCCUPIED, MapError, OccupancyMap, StationsError
from navbench.envs.pcg64_rows import uniform_rows

#: Candidate pairs per episode before a map is called too tight for its distance (see
#: :func:`draw_many`), and candidate pairs drawn at a time.
ATTEMPTS, PAIRS = 256, 16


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
    centre_m: NDArray[np.float64]  # each cell centre's distance to the nearest blocked centre
    stations: tuple[Station, ...] = ()
    _free: dict[float, FreeSpace] = field(default_factory=dict, repr=False)

    @functools.cached_property
    def bounds(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """The room's bounding box: its lower-left and upper-right corners (m, map frame)."""
        rows, cols = self.cells[:, 0], self.cells[:, 1]
        res, (ox, oy) = self.occupancy.resolution, self.occupancy.origin[:2]
        low = (ox + cols.min() * res, oy + rows.min() * res)
        return low, (ox + (cols.max() + 1) * res, oy + (rows.max() + 1) * res)

    @functools.cached_property
    def extent_m(self) -> float:
        """The diagonal of the room's bounding box (m): no two of its points are farther."""
        (x0, y0), (x1, y1) = self.bounds
        return math.hypot(x1 - x0, y1 - y0)

    @functools.cached_property
    def mask(self) -> NDArray[np.bool_]:
        """Which cells of the map are the room's (the map's shape)."""
        inside = np.zeros(self.occupancy.grid.shape, dtype=bool)
        inside[self.cells[:, 0], self.cells[:, 1]] = True
        return inside

    def free_space(self, keep_out: float) -> FreeSpace:
        """The robot centre's configuration space at the map's resolution: cell centres at
        least ``keep_out`` (m) from every blocked square (the distance between cell centres
        less half a cell: exact along the axes, up to 0.21 of a cell short diagonally), with
        its graph for the planner; computed once per ``keep_out``."""
        if keep_out not in self._free:
            from navbench.envs.planning import grid_graph

            res, (ox, oy) = self.occupancy.resolution, self.occupancy.origin[:2]
            free = (self.centre_m - res / 2 >= keep_out).T  # indexed (x, y), as the planner does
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
    if res > 2 * robot_radius:  # a metre a cell read as 0.05 m, say: a building kilometres wide
        width, height = occupancy.size_m
        warnings.warn(
            f"{occupancy.source}: cells of {res:g} m are wider than the robot ({2 * robot_radius:g}"
            f" m across) and the map {width:.3g} x {height:.3g} m: is resolution in metres a"
            " cell (a building's map: about 0.05)?",
            UserWarning,
            stacklevel=2,
        )
    obstacles = GridObstacles(blocked, res, occupancy.origin[:2])
    margin = robot_radius + spawn_clearance
    centre_to_blocked = obstacles.centre_distance[1:-1, 1:-1]  # outside the grid is blocked
    # every point of a cell whose centre is d from a blocked centre is >= d - res sqrt(2) from
    # that square (each is within res / sqrt(2) of its centre)
    fits = centre_to_blocked - res * math.sqrt(2) >= margin
    labels, count = ndimage.label(fits)
    if count == 0:
        width, height = occupancy.size_m
        raise MapError(
            f"{occupancy.source}: no free space where a robot of radius {robot_radius:g} m with "
            f"{spawn_clearance:g} m to spare fits in its {width:.3g} x {height:.3g} m (cells of "
            f"{res:g} m: is resolution in metres a cell?); use a smaller env.robot_radius or "
            f"env.spawn_clearance{_inverted(occupancy)}"
        )
    sizes = np.bincount(labels.ravel())[1:]
    # contiguous: the spawn search reads it every reset (argwhere gives a transposed view)
    cells = np.ascontiguousarray(np.argwhere(labels == 1 + int(np.argmax(sizes))))
    room = MapRoom(occupancy, obstacles, margin, cells, centre_to_blocked)
    if stations is not None:
        room.stations = load_stations(stations, room)
    return room


def load_stations(path: Path, room: MapRoom) -> tuple[Station, ...]:
    """The stations listed in the YAML file at ``path``, each checked to lie in ``room`` with
    the clearance a start needs; ``StationsError`` naming the file (and the station) otherwise."""
    import yaml

    try:
        data = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as error:
        raise StationsError(f"{path}: cannot read the stations file ({error})") from None
    if not isinstance(data, list) or len(data) < 2:
        raise StationsError(f"{path}: expected a list of at least two stations: - {{name, x, y}}")
    found = []
    for i, entry in enumerate(data):
        try:
            station = Station(str(entry["name"]), float(entry["x"]), float(entry["y"]))
        except (KeyError, TypeError, ValueError):
            raise StationsError(f"{path}: station {i + 1}: expected name, x and y (m)") from None
        if not in_room(room, np.array([station.x]), np.array([station.y]))[0]:
            raise StationsError(
                f"{path}: station {station.name!r} at ({station.x:g}, {station.y:g}) m is not in "
                f"the map's free space with {room.margin:g} m clearance; move it"
            )
        found.append(station)
    return tuple(found)


def in_room(room: MapRoom, x: NDArray[np.float64], y: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Whether points lie in a cell of the room with the clearance a start or goal needs."""
    row, col = room.obstacles.cell_of(x, y)
    inside = room.mask
    ok = (row >= 0) & (row < inside.shape[0]) & (col >= 0) & (col < inside.shape[1])
    ok[ok] = inside[row[ok], col[ok]]
    clear = room.obstacles.clearance(x, y, room.margin) >= room.margin  # exact up to the cap
    return ok & clear


def draw(room: MapRoom, rng: np.random.Generator, min_distance: float) -> dict[str, Any]:
    """One episode's ``start`` and ``goal`` (m, map frame) and the start ``heading`` (rad), as
    :func:`draw_many` draws them for a robot alone."""
    start, goal, heading = draw_many(room, [rng], min_distance)
    return {"start": tuple(start[0]), "goal": tuple(goal[0]), "heading": float(heading[0])}


def draw_many(
    room: MapRoom, rngs: Sequence[np.random.Generator], min_distance: float
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Each robot's ``start`` and ``goal`` ``(B, 2)`` (m) and ``heading`` ``(B,)`` (rad), from
    its own generator ``rngs[i]`` alone (the same whether it is drawn alone or among many):
    one block of uniforms, ``rng.random(1 + 6 * PAIRS)``, gives the heading and
    :data:`PAIRS` candidate pairs (two of the room's cells and a point in each); the first pair
    at least ``min_distance`` apart with both points in the room (:func:`in_room`) is used, else
    another block (rejection sampling: uniform over the valid pairs). With stations, two
    distinct stations instead. ``MapError`` when the room has no two points that far apart (or
    :data:`ATTEMPTS` candidates find none)."""
    blocks = uniform_rows(rngs, 1 + 6 * PAIRS)  # row i: rngs[i].random(1 + 6 * PAIRS)
    heading = -math.pi + 2.0 * math.pi * blocks[:, 0]
    if room.stations:
        count = len(room.stations)
        first = np.floor(blocks[:, 1] * count).astype(np.int64)
        second = np.floor(blocks[:, 2] * (count - 1)).astype(np.int64)
        second += second >= first
        places = np.array([(st.x, st.y) for st in room.stations])
        return places[first], places[second], heading
    check_extent(room, min_distance)
    start, goal, found = _first_pairs(room, blocks[:, 1:], min_distance)
    for i in np.flatnonzero(~found):
        for _ in range(ATTEMPTS // PAIRS):
            more = rngs[i].random((1, 6 * PAIRS))
            s, g, ok = _first_pairs(room, more, min_distance)
            if ok[0]:
                start[i], goal[i], found[i] = s[0], g[0], True
                break
        else:
            raise MapError(
                f"{room.occupancy.source}: {ATTEMPTS} draws found no start and goal "
                f"{min_distance:g} m apart where the robot fits ({_kept(room)}); {_SMALLER}"
            )
    return start, goal, heading


#: The fix for a room too small for the episodes asked of it.
_SMALLER = "use a smaller env.min_start_goal_distance, env.spawn_clearance or env.robot_radius"


def check_extent(room: MapRoom, min_distance: float) -> None:
    """``MapError`` naming the file and the fix unless two points of ``room`` may lie
    ``min_distance`` (m) apart."""
    if room.extent_m < min_distance:
        spans = math.floor(room.extent_m * 100) / 100  # never printed as far as min_distance
        raise MapError(
            f"{room.occupancy.source}: no two points of its free space are {min_distance:g} m "
            f"apart (where the robot fits, {_kept(room)}, it spans {spans:.2f} m); {_SMALLER}"
            f"{_inverted(room.occupancy)}"
        )


def _inverted(occupancy: OccupancyMap) -> str:
    """A hint for a map read inverted (``negate`` the wrong way: its walls read as free and its
    floor as occupied), when more of its cells read occupied than free; else nothing."""
    occupied, free = (occupancy.grid == OCCUPIED).mean(), occupancy.free().mean()
    if occupied <= free:
        return ""
    return (
        f" (or, if the map reads inverted, with {100 * occupied:.0f} % of its cells occupied "
        f"and {100 * free:.0f} % free, flip its negate)"
    )


def _kept(room: MapRoom) -> str:
    """The clearance a start or goal keeps, in words naming its two fields."""
    return f"{room.margin:g} m from walls: env.robot_radius + env.spawn_clearance"


def _first_pairs(
    room: MapRoom, uniforms: NDArray[np.float64], min_distance: float
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
    """The first valid candidate pair of each row of ``uniforms`` (``(B, 6 * PAIRS)``: per
    pair the two cells' picks and the two points' offsets in them): ``(start, goal, found)``
    (compiled where numba is, :func:`_first_pairs_numpy`'s numbers)."""
    if not grid_kernels.AVAILABLE:
        return _first_pairs_numpy(room, uniforms, min_distance)
    grid = room.obstacles
    found = np.empty(len(uniforms), dtype=np.bool_)
    points = np.zeros((len(uniforms), 4))
    grid_kernels.first_pairs(
        grid.padded, grid.centre_distance, room.mask, np.ascontiguousarray(room.cells),
        grid.resolution, *grid.origin, room.margin, float(min_distance),
        np.ascontiguousarray(uniforms, dtype=np.float64), found, points,
    )  # fmt: skip
    return points[:, :2], points[:, 2:], found


def _first_pairs_numpy(
    room: MapRoom, uniforms: NDArray[np.float64], min_distance: float
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
    """:func:`_first_pairs` in numpy (the reference, and the fallback without numba)."""
    b = len(uniforms)
    u = uniforms.reshape(b, PAIRS, 6)
    picks = np.minimum(np.floor(u[..., :2] * len(room.cells)).astype(np.int64), len(room.cells) - 1)
    cells = room.cells[picks]  # (B, P, 2 points, [row, col])
    res, (ox, oy) = room.occupancy.resolution, room.occupancy.origin[:2]
    x = ox + (cells[..., 1] + u[..., 2:4]) * res  # (B, P, 2 points)
    y = oy + (cells[..., 0] + u[..., 4:6]) * res
    untried = np.hypot(x[..., 1] - x[..., 0], y[..., 1] - y[..., 0]) >= min_distance
    valid = np.zeros((b, PAIRS), dtype=bool)
    # each row's pairs far enough apart are tested in order, and none after its first in the
    # room (nearly every pair is: the room's cells fit the robot): the same first valid pair
    # as testing them all, at a pair or two a row
    pending = untried.any(axis=1)
    while pending.any():
        rows = np.flatnonzero(pending)
        pairs = np.argmax(untried[rows], axis=1)
        inside = in_room(room, x[rows, pairs].ravel(), y[rows, pairs].ravel()).reshape(-1, 2)
        valid[rows, pairs] = ok = inside.all(axis=1)
        untried[rows, pairs] = False
        pending[rows] = ~ok & untried[rows].any(axis=1)
    first = np.argmax(valid, axis=1)
    every = np.arange(b)
    start = np.stack([x[every, first, 0], y[every, first, 0]], axis=1)
    goal = np.stack([x[every, first, 1], y[every, first, 1]], axis=1)
    return start, goal, valid.any(axis=1)
