"""Relative map entries are kept as written and found again in the folder a run was launched
in."""

from navbench.envs.mapworld.launch_folder import found_from, launch_folder, relative_entries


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


def test_an_entry_missing_here_is_found_in_the_launch_folder(tmp_path, monkeypatch):
    home, elsewhere = tmp_path / "home", tmp_path / "elsewhere"
    (home / "maps").mkdir(parents=True)
    (home / "maps" / "a.yaml").write_text("x")
    (home / "st.yaml").write_text("x")
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    params = {"map": ["depot", "maps/a.yaml", "maps/gone.yaml"], "stations": "st.yaml", "k": 1}
    found = found_from(params, str(home))
    assert found == {
        "map": ["depot", str(home / "maps" / "a.yaml"), "maps/gone.yaml"],  # gone: named later
        "stations": str(home / "st.yaml"),
        "k": 1,
    }
    assert found_from(params, None) is params


def test_an_entry_the_working_folder_holds_is_read_from_here(tmp_path, monkeypatch):
    """From the launch folder itself (or where the same relative file exists) nothing
    changes: the entry stays as written."""
    home = tmp_path / "home"
    home.mkdir()
    (tmp_path / "a.yaml").write_text("here")
    (home / "a.yaml").write_text("there")
    monkeypatch.chdir(tmp_path)
    assert found_from({"map": "a.yaml"}, str(home)) == {"map": "a.yaml"}
