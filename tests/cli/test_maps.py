"""`--map` on the command line: a real building by name or path, and a bad map refused in one
line before anything is made."""

from typer.testing import CliRunner

from navbench.cli import app

runner = CliRunner()


def test_spec_show_with_map_takes_the_map_worlds_own_defaults():
    result = runner.invoke(app, ["spec", "show", "--map", "willow,depot"])
    assert result.exit_code == 0, result.output
    assert 'name: "navbench/IndoorNavMap-v0"  # flag' in result.output
    assert "max_speed: 1.0  # default" in result.output  # a delivery robot's, not the room's 2.0
    assert '- "willow"' in result.output or '["willow", "depot"]' in result.output


def test_a_bad_map_is_one_line_naming_the_file_and_nothing_is_made(tmp_path):
    bad = tmp_path / "office.yaml"
    bad.write_text("image: office.pgm\nresolution: 0\norigin: [0, 0, 0]\nnegate: 0\n")
    for maps, message in (
        (str(tmp_path / "nowhere.yaml"), "nowhere.yaml: no such map file"),
        (str(bad), "office.yaml"),
    ):
        runs = tmp_path / "runs"
        result = runner.invoke(app, ["train", "--map", maps, "--runs", str(runs), "-q"])
        assert result.exit_code == 2, result.output
        lines = [ln for ln in result.output.splitlines() if ln.strip()]
        assert len(lines) == 1 and message in lines[0], result.output
        assert not runs.exists()


def test_a_maps_folder_or_typo_is_answered_with_the_map_meant(tmp_path, monkeypatch):
    """Seen in a walk: a ROS map's folder as --map said "Is a directory", and a typo got no
    hint."""
    monkeypatch.chdir(tmp_path)
    wing = tmp_path / "buildings" / "east-wing"
    wing.mkdir(parents=True)
    (wing / "map.yaml").write_text("image: map.pgm\n")
    (wing / "stations.yaml").write_text("[]\n")  # beside it: the map is still map.yaml
    for maps, line in (
        ("buildings/east-wing", "buildings/east-wing: a folder, not a map YAML; its map:"
         " buildings/east-wing/map.yaml"),
        ("buildings/east-wnig/map.yaml", "buildings/east-wnig/map.yaml: no such map file; did"
         " you mean buildings/east-wing/map.yaml?"),
        ("depto", "depto: no such map file; did you mean depot?"),
    ):  # fmt: skip
        result = runner.invoke(app, ["train", "--map", maps, "--runs", "runs", "-q"])
        assert result.exit_code == 2 and line in " ".join(result.output.split()), result.output
    assert not (tmp_path / "runs").exists()


def test_a_bad_maps_line_names_env_map_and_keeps_its_brackets(tmp_path, monkeypatch):
    """A relative map name was glued onto the field (``env.depo:``, ``env.typo.yaml:``), and
    the line's ``[x, y, yaw]`` was read as markup and dropped."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "typo.yaml").write_text(
        "image: m.png\nresolution: 0.05\norigin: [-6.0 -4.0 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\n"
    )
    for maps, line in (
        ("depo", "error: env.map: depo: no such map file; did you mean depot?"),
        ("typo.yaml", "error: env.map: typo.yaml: origin: expected [x, y, yaw], got"),
    ):
        result = runner.invoke(app, ["train", "--map", maps, "--runs", "runs", "-q"])
        lines = [ln for ln in result.output.splitlines() if ln.strip()]
        assert result.exit_code == 2 and len(lines) == 1, result.output
        assert lines[0].startswith(line), lines[0]
    assert not (tmp_path / "runs").exists()


def test_evaluate_maps_is_refused_in_one_line_for_a_world_without_maps(tmp_path):
    args = ["evaluate", "--algo", "reactive", "--maps", "willow", "--runs", str(tmp_path)]
    result = runner.invoke(app, [*args, "--episodes", "1"])
    assert result.exit_code == 2
    assert "--maps: navbench/IndoorNav-v0 has no maps" in result.output


def test_a_maps_ignored_yaw_is_one_warning_line(tmp_path):
    """It was Python's warning: the file and line of navbench's code, the category, the source
    line."""
    import subprocess
    import sys

    import yaml

    from tests.envs.mapworld.test_world import _corridor_map

    path = _corridor_map(tmp_path)
    data = yaml.safe_load(path.read_text())
    path.write_text(yaml.safe_dump({**data, "origin": [0.0, 0.0, 1.57]}))
    show = "from navbench.cli import main; main()"
    args = ["spec", "show", "--map", str(path), "--set", "env.min_start_goal_distance=1"]
    done = subprocess.run([sys.executable, "-c", show, *args], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    (line,) = [ln for ln in done.stderr.splitlines() if ln.strip()]
    assert line == f"warning: {path}: origin: a yaw of 1.57 rad is ignored (as Nav2's " + (
        "costmaps ignore it): the grid is laid out unrotated in the map frame"
    )


def test_a_run_on_a_relative_map_resumes_evaluates_and_exports_from_another_folder(
    tmp_path, monkeypatch
):
    """The entries are recorded as written, so from any folder but the training one the map
    was not found (``maps/corridor.yaml: no such map file``); it is now found in the folder
    the run was launched in. The run's policies, labels and export keep the entries as
    written: a baseline evaluated in its world from either folder is in the same world."""
    import json

    import onnx
    import yaml

    from navbench.envs.mapworld.launch_folder import LAUNCH_DIR_KEY
    from navbench.evaluation.world_label import EVAL_ENV_TAG
    from navbench.spec import load_spec
    from navbench.tracking import Tracker
    from navbench.training import run as training_run
    from navbench.training.checkpoints import load_policy
    from tests.envs.mapworld.test_world import _corridor_map

    home, elsewhere = tmp_path / "home", tmp_path / "elsewhere"
    (home / "maps").mkdir(parents=True)
    elsewhere.mkdir()
    _corridor_map(home / "maps")
    stations = [{"name": "a", "x": 1.5, "y": 1.5}, {"name": "b", "x": 4.0, "y": 1.5}]
    (home / "maps" / "stops.yaml").write_text(yaml.safe_dump(stations))
    runs = tmp_path / "runs"
    monkeypatch.chdir(home)
    sets = [
        "env.name=navbench/IndoorNavMap-v0",
        "env.map=maps/corridor.yaml",
        "env.stations=maps/stops.yaml",
        "env.min_start_goal_distance=1",
        "algo.name=td3",
        "algo.hidden=[8]",
        "train.episodes=2",
        "train.seeds=[0]",
        f"tracking.out={runs}",
    ]
    stopped = training_run.train(load_spec(None, sets), should_stop=lambda: True)
    assert not stopped.finished
    monkeypatch.chdir(elsewhere)
    result = runner.invoke(app, ["train", "--resume", "latest", "--runs", str(runs), "-q"])
    assert result.exit_code == 0, result.output
    policy = next(runs.glob("checkpoints/*/policies/td3_seed0.pt"))
    metadata = load_policy(policy).metadata
    assert metadata[LAUNCH_DIR_KEY] == str(home)  # resumed here, found there
    assert metadata["env_params"]["map"] == "maps/corridor.yaml"
    for target in ("latest", str(policy), str(policy.parents[1] / "trainer.pt")):
        args = ["evaluate", target, "--episodes", "2", "--runs", str(runs), "-q"]
        result = runner.invoke(app, args)
        assert result.exit_code == 0, result.output
    for folder in (home, elsewhere):
        monkeypatch.chdir(folder)
        args = ["evaluate", "--algo", "reactive", "--env-from", "latest", "--episodes", "1"]
        result = runner.invoke(app, [*args, "--runs", str(runs), "-q"])
        assert result.exit_code == 0, result.output
    tracker = Tracker.connect(None, runs, create=False)
    ids = [e.experiment_id for e in tracker.experiments()]
    baselines = tracker.search_runs(ids, "tags.`navbench.kind` = 'baseline'")
    worlds = {run.data.tags[EVAL_ENV_TAG] for run in baselines}
    assert len(baselines) == 2 and len(worlds) == 1 and "stations=maps/stops.yaml" in worlds.pop()
    out = elsewhere / "td3.onnx"
    result = runner.invoke(app, ["export", str(policy), "--out", str(out)])
    assert result.exit_code == 0, result.output
    meta = {p.key: p.value for p in onnx.load(out).metadata_props}
    assert json.loads(meta["navbench.env_params"])["stations"] == "maps/stops.yaml"
    # a checkpoint's agent exports in its own world (it was the lattice room's, unchecked)
    checkpoint = policy.parents[1] / "trainer.pt"
    result = runner.invoke(app, ["export", str(checkpoint), "--seed", "0", "--out", str(out)])
    assert result.exit_code == 0, result.output
    meta = {p.key: p.value for p in onnx.load(out).metadata_props}
    assert meta["navbench.env"] == "navbench/IndoorNavMap-v0"
    assert json.loads(meta["navbench.env_params"])["map"] == "maps/corridor.yaml"


def test_a_bad_stations_file_is_named_as_env_stations(tmp_path):
    """Its lines named ``env.map``, the field of the other file."""
    one = tmp_path / "one.yaml"
    one.write_text("- {name: dock, x: 2.0, y: 3.0}\n")
    for path, message in ((one, "expected a list of at least two stations"),
                          (tmp_path / "none.yaml", "cannot read the stations file")):  # fmt: skip
        args = ["spec", "show", "--map", "depot", "--set", f"env.stations={path}"]
        result = runner.invoke(app, args)
        lines = [ln for ln in result.output.splitlines() if ln.strip()]
        assert result.exit_code == 2 and len(lines) == 1, result.output
        assert lines[0].startswith(f"error: env.stations: {path}: {message}"), lines[0]


def test_evaluate_takes_trains_and_renders_spelling_of_its_maps(tmp_path):
    """train and render say --map, evaluate --maps: each takes the other's spelling."""
    import pandas as pd

    args = ["evaluate", "--algo", "reactive", "--env-from", "examples/maps/depot-quick.yaml"]
    args += ["--map", "willow", "--episodes", "1", "--out", str(tmp_path), "-q"]
    result = runner.invoke(app, [*args, "--runs", str(tmp_path / "runs")])
    assert result.exit_code == 0, result.output
    assert set(pd.read_csv(tmp_path / "summary.csv")["map"]) == {"willow"}
