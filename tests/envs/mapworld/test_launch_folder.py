"""Relative map entries are kept as written and found again in the folder a run was launched
in."""

import pytest

from navbench.envs.mapworld.config import map_path, occupancy_of
from navbench.envs.mapworld.launch_folder import (
    launch_folder,
    located,
    relative_entries,
    search_also,
    searched,
)
from navbench.envs.mapworld.occupancy import MapError


def test_relative_entries_are_the_relative_paths_of_map_and_stations_only(tmp_path):
    absolute = str(tmp_path / "b.yaml")
    params = {"map": ("depot", "maps/a.yaml", absolute), "stations": "st.yaml", "seed": "x.yaml"}
    assert relative_entries(params) == ["maps/a.yaml", "st.yaml"]
    assert relative_entries({"map": "willow"}) == [] and relative_entries({}) == []


def test_the_launch_folder_is_recorded_only_for_relative_entries(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert launch_folder({"map": "maps/a.yaml"}) == str(tmp_path)
    assert launch_folder({"map": "depot"}) is None
    assert launch_folder({"n_obstacles": 3}) is None


def _two_folders(tmp_path, monkeypatch):
    home, elsewhere = tmp_path / "home", tmp_path / "elsewhere"
    (home / "maps").mkdir(parents=True)
    (home / "maps" / "a.yaml").write_text("x")
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    return home, elsewhere


def test_an_entry_missing_here_is_found_in_a_searched_launch_folder(tmp_path, monkeypatch):
    home, _ = _two_folders(tmp_path, monkeypatch)
    assert located("maps/a.yaml").as_posix() == "maps/a.yaml"  # nothing searched yet
    search_also(str(home))
    search_also(None)
    assert searched() == [home]
    assert located("maps/a.yaml") == home / "maps" / "a.yaml"
    assert map_path("maps/a.yaml") == home / "maps" / "a.yaml" and map_path("depot").exists()
    assert located("maps/gone.yaml").as_posix() == "maps/gone.yaml"  # named missing later


def test_a_resumed_run_records_the_folder_its_entries_were_found_in(tmp_path, monkeypatch):
    """Resumed from elsewhere, its policies must name the training folder, not this one."""
    home, _ = _two_folders(tmp_path, monkeypatch)
    search_also(str(home))
    assert launch_folder({"map": "maps/a.yaml"}) == str(home)


def test_the_working_folder_comes_first(tmp_path, monkeypatch):
    """An entry given on the command line means what it always did: from here."""
    home, elsewhere = _two_folders(tmp_path, monkeypatch)
    (elsewhere / "maps").mkdir()
    (elsewhere / "maps" / "a.yaml").write_text("here")
    search_also(str(home))
    with pytest.warns(UserWarning, match="another file of that name"):
        assert located("maps/a.yaml").as_posix() == "maps/a.yaml"


def test_a_map_in_neither_folder_names_the_folders_looked_in(tmp_path, monkeypatch):
    home, _ = _two_folders(tmp_path, monkeypatch)
    search_also(str(home))
    try:
        occupancy_of("maps/gone.yaml")
    except MapError as error:
        message = str(error)
    assert message.startswith(f"maps/gone.yaml: no such map file (looked in the working folder "
                              f"and the run's {home}); give a map YAML's path")  # fmt: skip


def test_the_same_relative_name_in_another_folder_is_another_map(tmp_path, monkeypatch):
    """The cache was keyed by the name as written and the files' times, which copies keep:
    after a change of folder the first folder's map was served for the second's file."""
    import os

    from tests.envs.mapworld.test_world import _corridor_map

    small, large = tmp_path / "small", tmp_path / "large"
    for folder in (small, large):
        folder.mkdir()
        _corridor_map(folder)
    data = (large / "corridor.yaml").read_text().replace("resolution: 0.1", "resolution: 0.2")
    (large / "corridor.yaml").write_text(data)
    for name in ("corridor.yaml", "corridor.png"):
        stamp = (small / name).stat()
        os.utime(large / name, ns=(stamp.st_atime_ns, stamp.st_mtime_ns))
    sizes = []
    for folder in (small, large):
        monkeypatch.chdir(folder)
        sizes.append(occupancy_of("corridor.yaml").resolution)
    assert sizes == [0.1, 0.2]


def test_another_file_of_the_name_here_is_read_with_a_warning(tmp_path, monkeypatch):
    """A helper's walk evaluated a run from a folder holding another ``lab/lab.yaml`` (an
    empty room): its results went to the run's map column without a word."""
    import warnings

    from tests.envs.mapworld.test_world import _corridor_map

    home, elsewhere = _two_folders(tmp_path, monkeypatch)
    (home / "maps" / "a.yaml").unlink()
    for folder in (home, elsewhere):
        (folder / "maps").mkdir(exist_ok=True)
        _corridor_map(folder / "maps", "a")
    search_also(str(home))
    with warnings.catch_warnings():
        warnings.filterwarnings("error", message=".*another file")  # the same files: silent
        assert located("maps/a.yaml").as_posix() == "maps/a.yaml"
    image = elsewhere / "maps" / "a.png"
    image.write_bytes(image.read_bytes() + b"\0")  # the same YAML, another image
    monkeypatch.setattr("navbench.envs.mapworld.launch_folder._CHECKED", set())
    with pytest.warns(UserWarning, match=f"another file of that name than the run's folder {home}"):
        assert located("maps/a.yaml").as_posix() == "maps/a.yaml"
    with warnings.catch_warnings():
        warnings.filterwarnings("error", message=".*another file")  # said once
        located("maps/a.yaml")
