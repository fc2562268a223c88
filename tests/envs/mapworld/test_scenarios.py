"""Starts and goals on a map: in free space where the robot fits, in one connected region, far
enough apart, or between stations; a map where none fit is one clear line."""

from pathlib import Path

import numpy as np
import pytest
import yaml
from PIL import Image
from scipy import ndimage

from navbench.envs.mapworld.occupancy import MapError, load_map
from navbench.envs.mapworld.scenarios import draw, map_room

MAPS = Path(__file__).resolve().parents[3] / "navbench" / "data" / "maps"


def _map(folder, free, resolution=0.1):
    """A map whose free cells are ``free`` (bool, row 0 at the bottom), the rest occupied."""
    Image.fromarray(np.where(np.flipud(free), 254, 0).astype(np.uint8)).save(folder / "m.png")
    data = {"image": "m.png", "resolution": resolution, "origin": [1.0, -2.0, 0.0], "negate": 0}
    (folder / "m.yaml").write_text(
        yaml.safe_dump({**data, "occupied_thresh": 0.65, "free_thresh": 0.196})
    )
    return load_map(folder / "m.yaml")


def test_starts_and_goals_in_the_willow_office_fit_the_robot_and_are_far_apart():
    office = load_map(MAPS / "willow" / "willow-full.yaml")
    room = map_room(office, robot_radius=0.3, spawn_clearance=0.2)
    rng = np.random.default_rng(0)
    labels, _ = ndimage.label(office.free())
    regions = set()
    for _ in range(40):
        episode = draw(room, rng, min_distance=15.0)
        (sx, sy), (gx, gy) = episode["start"], episode["goal"]
        assert np.hypot(gx - sx, gy - sy) >= 15.0
        clear = room.obstacles.clearance(np.array([sx, gx]), np.array([sy, gy]), 2.0)
        assert (clear >= 0.5).all()
        row, col = room.obstacles.cell_of(np.array([sx, gx]), np.array([sy, gy]))
        regions |= set(labels[row, col].tolist())
    assert len(regions) == 1  # one connected region of free space


def test_only_the_largest_region_where_the_robot_fits_is_used(tmp_path):
    free = np.zeros((20, 60), dtype=bool)
    free[2:18, 2:30] = True  # the larger room
    free[2:10, 40:50] = True  # a closet apart from it
    room = map_room(_map(tmp_path, free), robot_radius=0.2, spawn_clearance=0.0)
    rng = np.random.default_rng(1)
    for _ in range(30):
        episode = draw(room, rng, min_distance=1.0)
        assert all(1.0 + 0.2 < x < 1.0 + 3.0 for x in (episode["start"][0], episode["goal"][0]))


def test_a_map_where_no_robot_fits_or_nothing_is_far_enough_apart_is_named(tmp_path):
    free = np.zeros((10, 10), dtype=bool)
    free[4:6, 4:6] = True  # 0.2 m of free space
    with pytest.raises(MapError, match=r"m.yaml: no free space where a robot of radius 0.3 m"):
        map_room(_map(tmp_path, free), robot_radius=0.3, spawn_clearance=0.0)
    # its size in metres, for a resolution off by a factor (a walk's 0.005 for 0.05)
    with pytest.raises(MapError, match=r"fits in its 1 x 1 m \(cells of 0.1 m: is resolution in"):
        map_room(_map(tmp_path, free), robot_radius=0.3, spawn_clearance=0.0)
    free[1:9, 1:9] = True  # 0.8 m across
    room = map_room(_map(tmp_path, free), robot_radius=0.1, spawn_clearance=0.0)
    with pytest.raises(MapError, match=r"no two points of its free space are 5 m apart") as e:
        draw(room, np.random.default_rng(0), min_distance=5.0)
    assert "negate" not in str(e.value)  # more of it is free than occupied: read as meant


def test_a_map_read_inverted_is_told_to_flip_its_negate(tmp_path):
    """A 6 x 4 m room with walls a cell thick, its negate set the wrong way: the walls read as
    the only free space, which the room-too-small line alone would not explain."""
    free = np.zeros((40, 60), dtype=bool)
    free[1:-1, 1:-1] = True
    _map(tmp_path, free)
    data = yaml.safe_load((tmp_path / "m.yaml").read_text())
    (tmp_path / "m.yaml").write_text(yaml.safe_dump({**data, "negate": 1}))
    inverted = load_map(tmp_path / "m.yaml")
    with pytest.raises(MapError, match=r"with 92 % of its cells occupied and 8 % free, flip"):
        map_room(inverted, robot_radius=0.3, spawn_clearance=0.0)


def test_stations_make_a_delivery_round_and_one_in_a_wall_is_named(tmp_path):
    free = np.zeros((30, 30), dtype=bool)
    free[1:29, 1:29] = True
    occupancy = _map(tmp_path, free)
    stops = [{"name": "dock", "x": 1.5, "y": -1.5}, {"name": "ward", "x": 3.5, "y": 0.5}]
    (tmp_path / "stations.yaml").write_text(yaml.safe_dump(stops))
    room = map_room(occupancy, 0.2, 0.0, tmp_path / "stations.yaml")
    episodes = [draw(room, np.random.default_rng(s), 0.0) for s in range(10)]
    assert {(e["start"], e["goal"]) for e in episodes} == {
        ((1.5, -1.5), (3.5, 0.5)),
        ((3.5, 0.5), (1.5, -1.5)),
    }
    stops.append({"name": "lift", "x": 1.02, "y": 0.0})  # in the wall on the left
    (tmp_path / "stations.yaml").write_text(yaml.safe_dump(stops))
    with pytest.raises(MapError, match=r"stations.yaml: station 'lift' at \(1.02, 0\) m is not"):
        map_room(occupancy, 0.2, 0.0, tmp_path / "stations.yaml")


def test_a_map_whose_image_is_edited_is_read_again_with_its_room(tmp_path):
    """Fixing a map is usually painting the PGM (or PNG): the YAML is untouched, and an env
    built afterwards in the same process must see the new wall."""
    import os

    from navbench.envs.mapworld.config import occupancy_of, room_of

    free = np.zeros((40, 40), dtype=bool)
    free[2:-2, 2:-2] = True
    _map(tmp_path, free)
    name = str(tmp_path / "m.yaml")
    before = room_of(name, 0.2, 0.1)
    assert (occupancy_of(name).grid == 0).sum() == 36 * 36
    free[:, 20] = False  # a wall down the middle, painted into the image only
    Image.fromarray(np.where(np.flipud(free), 254, 0).astype(np.uint8)).save(tmp_path / "m.png")
    stamp = (tmp_path / "m.png").stat().st_mtime + 5
    os.utime(tmp_path / "m.png", (stamp, stamp))  # (a file system's mtime may be coarse)
    assert (occupancy_of(name).grid == 0).sum() == 36 * 35
    after = room_of(name, 0.2, 0.1)
    assert after is not before and len(after.cells) < len(before.cells)
    assert room_of(name, 0.2, 0.1) is after  # read once per version


def test_cells_wider_than_the_robot_are_warned_of(tmp_path, recwarn):
    """Seen in a walk: `resolution: 5` (for 0.05) made the depot 3 x 1.5 km, trained on
    without a word."""
    free = np.zeros((40, 80), dtype=bool)
    free[2:38, 2:78] = True
    map_room(_map(tmp_path, free, resolution=0.1), robot_radius=0.25, spawn_clearance=0.0)
    assert not [w for w in recwarn if "cells of" in str(w.message)]
    with pytest.warns(UserWarning, match=r"m.yaml: cells of 5 m are wider than the robot \(0.5 m"):
        map_room(_map(tmp_path, free, resolution=5.0), robot_radius=0.25, spawn_clearance=0.0)
