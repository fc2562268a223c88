"""examples/deploy/: a committed paper policy, exported to ONNX, drives held-out scenarios in a
clean environment (numpy and onnxruntime only: no torch, no navbench) to the outcome
navbench evaluate gives them, step for step."""

from __future__ import annotations

import importlib
import json
import subprocess
import sys
from pathlib import Path

import pytest

from navbench import load_policy
from navbench.deploy import export_policy
from navbench.deploy.scenario import scenario_of
from navbench.evaluation.episodes import evaluation_seeds, run_episodes

ROOT = Path(__file__).resolve().parents[1]
DRIVE = ROOT / "examples" / "deploy" / "drive.py"
POLICY = ROOT / "examples" / "paper" / "policies" / "td3_seed0.pt"
#: What drive.py may import beyond the standard library: numpy, onnxruntime and its own needs.
ALLOWED = ("numpy", "onnxruntime", "flatbuffers", "packaging", "google.protobuf")
PARAMS = {"n_obstacles": 150}
EPISODES = 12


def _clean_site(folder: Path) -> Path:
    """A folder holding only the allowed packages (links to the installed ones)."""
    folder.mkdir()
    for name in ALLOWED:
        top = name.split(".")[0]
        package = Path(importlib.import_module(name).__file__).parent
        while package.name != top:
            package = package.parent
        for path in (package, package.with_name(f"{top}.libs")):
            if path.exists() and not (folder / path.name).exists():
                (folder / path.name).symlink_to(path)
    return folder


def _run_clean(site: Path, *args: str) -> subprocess.CompletedProcess[str]:
    """``python -S -E``: no site-packages, no PYTHONPATH; only ``site`` on the path."""
    boot = (
        "import runpy, sys; sys.path.insert(0, sys.argv.pop(1)); sys.argv.pop(0); "
        "runpy.run_path(sys.argv[0], run_name='__main__')"
    )
    command = [sys.executable, "-S", "-E", "-c", boot, str(site), *args]
    return subprocess.run(command, capture_output=True, text=True, timeout=600, cwd=site.parent)


@pytest.fixture(scope="module")
def clean(tmp_path_factory):
    folder = tmp_path_factory.mktemp("deploy")
    site = _clean_site(folder / "site")
    probe = folder / "probe.py"
    probe.write_text("import torch\n")
    assert _run_clean(site, str(probe)).returncode != 0  # torch is out of reach there
    probe.write_text("import navbench\n")
    assert _run_clean(site, str(probe)).returncode != 0  # so is navbench
    return folder, site


def test_the_onnx_policy_drives_each_scenario_as_navbench_evaluate_does(clean):
    folder, site = clean
    policy = load_policy(POLICY)
    model = export_policy(policy, folder / "td3.onnx").path
    seeds = evaluation_seeds(EPISODES)
    expected = run_episodes(policy, seeds, PARAMS, "navbench/IndoorNav-v0")
    outcomes = set()
    for seed, episode in zip(seeds, expected, strict=True):
        scenario = folder / f"scenario_{seed}.json"
        scenario.write_text(json.dumps(scenario_of(seed, PARAMS)))
        done = _run_clean(site, str(DRIVE), str(model), str(scenario))
        assert done.returncode == 0, done.stderr
        driven = json.loads(done.stdout)
        outcome = "success" if episode.success else "collision" if episode.collision else "timeout"
        assert (driven["outcome"], driven["steps"]) == (outcome, episode.steps), seed
        outcomes.add(outcome)
    assert {"success", "collision"} <= outcomes  # both kinds of ending are reproduced


def test_a_file_that_is_not_a_navbench_export_is_one_line(clean):
    folder, site = clean
    other = folder / "other.onnx"
    import onnx
    from onnx import TensorProto, helper

    node = helper.make_node("Identity", ["obs"], ["action"])
    graph = helper.make_graph(
        [node],
        "g",
        [helper.make_tensor_value_info("obs", TensorProto.FLOAT, [1, 2])],
        [helper.make_tensor_value_info("action", TensorProto.FLOAT, [1, 2])],
    )
    onnx.save(helper.make_model(graph, opset_imports=[helper.make_opsetid("", 18)]), other)
    scenario = folder / "s.json"
    scenario.write_text(json.dumps(scenario_of(evaluation_seeds(1)[0], PARAMS)))
    done = _run_clean(site, str(DRIVE), str(other), str(scenario))
    assert done.returncode != 0
    assert done.stderr.strip().endswith("not a navbench export (no navbench.layout metadata)")
    # a map world's export, a file that is not ONNX, a missing one, a missing scenario: each
    # was a traceback (or, the map world's, a drive in the wrong world)
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 18)])
    for key, value in (("navbench.layout", "{}"), ("navbench.env", "navbench/IndoorNavMap-v0")):
        model.metadata_props.add(key=key, value=value)
    onnx.save(model, folder / "depot.onnx")
    (folder / "td3.pt").write_bytes(b"PK\x03\x04 not onnx")
    empty = folder / "empty.json"
    empty.write_text("{}")
    for model_path, scenario_path, message in (
        (folder / "depot.onnx", scenario, "a policy of navbench/IndoorNavMap-v0; this script"),
        (folder / "td3.pt", scenario, "cannot be loaded as an ONNX model"),
        (folder / "gone.onnx", scenario, "cannot be loaded as an ONNX model"),
        (other, folder / "gone.json", "gone.json: cannot read the scenario"),
        (scenario, other, "other.onnx: cannot read the scenario"),  # the two swapped
        (other, empty, "not a scenario of examples/deploy/scenario.py (missing: arena_size_m,"),
        (other, _changed(folder, scenario, obstacles_m="x"), "obstacles_m must be [x, y] pairs"),
        (other, _changed(folder, scenario, start_m=[1.0]), "start_m must be two numbers, finite"),
        (other, _changed(folder, scenario, max_steps=None), "max_steps must be a number, finite"),
        (other, _changed(folder, scenario, max_steps="300"), "max_steps must be a number, finite"),
        (other, _changed(folder, scenario, max_steps=300.0), "max_steps must be a whole number"),
        (other, _changed(folder, scenario, arena_size_m=["60", 60]), "arena_size_m must be two"),
        (other, _changed(folder, scenario, heading_rad=True), "heading_rad must be a number"),
    ):
        done = _run_clean(site, str(DRIVE), str(model_path), str(scenario_path))
        lines = done.stderr.strip().splitlines()
        assert done.returncode != 0 and len(lines) == 1 and message in lines[0], done.stderr


def _changed(folder: Path, scenario: Path, **fields: object) -> Path:
    """A copy of ``scenario`` with ``fields`` set (a walk's malformed scenarios were
    tracebacks)."""
    changed = folder / f"changed_{len(list(folder.glob('changed_*')))}.json"
    changed.write_text(json.dumps({**json.loads(scenario.read_text()), **fields}))
    return changed


def test_an_old_policy_files_export_says_its_room_and_drive_refuses_another(clean, tmp_path):
    """Seen in a walk: the paper policy (a navbench 0.1 file, naming no parameters) exported
    with env_params {}, so drive.py drove it in a 24 m room without a word."""
    import onnx

    _folder, site = clean
    model = export_policy(str(POLICY), tmp_path / "td3.onnx").path  # a file, by the API
    meta = {p.key: p.value for p in onnx.load(model).metadata_props}
    assert json.loads(meta["navbench.env_params"])["arena_size"] == [60.0, 60.0]
    note = meta["navbench.env_params_note"]
    assert note.startswith("the policy file does not name arena_size, obstacle_radius,")
    assert "not necessarily the training's" in note
    assert meta["navbench.source"] == str(POLICY)
    small = tmp_path / "small.json"
    small.write_text(json.dumps(scenario_of(evaluation_seeds(1)[0], {"arena_size": (24.0, 24.0),
                                "n_obstacles": 0, "min_start_goal_distance": 10.0})))  # fmt: skip
    refused = _run_clean(site, str(DRIVE), str(model), str(small))
    assert refused.returncode != 0
    assert "arena_size_m is [24.0, 24.0], the policy was trained with arena_size [60.0, 60.0]" in (
        refused.stderr
    )
    scenario = ROOT / "examples" / "deploy" / "scenario.py"
    folder = subprocess.run([sys.executable, str(scenario), "--out", str(tmp_path)],
                            capture_output=True, text=True, timeout=600)  # fmt: skip
    assert folder.returncode == 2  # was a traceback (IsADirectoryError)
    assert folder.stderr.strip() == f"error: --out: {tmp_path} is a folder; give --out a file name"


def test_the_scripts_observation_is_navbench_deploys():
    """drive.py's numpy copy of the scan adapter reads every scan as navbench.deploy does,
    invalid readings, full circles from 0, partial scans written past pi and goals behind
    included, and refuses the scans it refuses, naming the same field."""
    import math
    import runpy

    import numpy as np

    from navbench.deploy import observation_layout, scan_observation

    observation = runpy.run_path(str(DRIVE))["observation"]
    rng = np.random.default_rng(3)
    layout = observation_layout("navbench/IndoorNav-v0")
    described = layout.describe()
    for trial in range(200):
        count = int(rng.integers(200, 800))
        full = trial % 2 == 0
        start = 0.0 if full else -math.pi / 2 - 0.01
        start += 2 * math.pi if trial % 3 == 0 else 0.0  # angles counted from 0 to 2 pi
        increment = (2 * math.pi if full else math.pi + 0.05) / count
        if trial % 4 == 0:  # as a LaserScan holds it (float32): a full circle just under 2 pi
            increment = float(np.float32(increment))
        ranges = rng.uniform(0.0, 15.0, count)
        ranges[rng.random(count) < 0.1] = rng.choice([np.inf, -np.inf, np.nan])
        goal = tuple(rng.uniform(-80, 80, 2))
        speed = float(rng.uniform(-0.5, 3.0))
        args = (ranges, start, increment, 12.0, goal, speed)
        expected = scan_observation(layout, *args, range_min=0.1)
        np.testing.assert_array_equal(observation(described, *args, range_min=0.1), expected)
    scan = (np.ones(360), -math.pi, math.pi / 180, 12.0, (1.0, 0.0), 0.0)
    for field, at, bad in (
        ("angle_min", 1, math.nan),
        ("angle_increment", 2, -math.pi / 180),
        ("angle_increment", 2, math.inf),
        ("range_max", 3, math.inf),
        ("angle_min, angle_increment", 2, math.pi / 360),  # covers half a circle
        ("angle_increment", 2, 1.0),  # a degree written as 1: 360 beams span 360 rad
        ("ranges", 0, np.ones((2, 180))),
    ):
        args = (*scan[:at], bad, *scan[at + 1 :])
        for adapter, layout_of in ((scan_observation, layout), (observation, described)):
            with pytest.raises(ValueError, match=f"^{field}: "):
                adapter(layout_of, *args)
    two_beams = (np.ones(2), -math.pi, math.pi, 12.0, (1.0, 0.0), 0.0)  # wider than the rays
    for adapter, layout_of in ((scan_observation, layout), (observation, described)):
        with pytest.raises(ValueError, match=r"^angle_increment: "):
            adapter(layout_of, *two_beams)


def test_a_policy_of_another_room_drives_the_room_scenario_py_makes_from_it(clean, tmp_path):
    """Seen in a walk: a 24 m room's policy was driven in the default 60 m room for 300 steps
    without a word, and scenario.py could make no other room (nor said a bad count in one
    line)."""
    import torch

    _folder, site = clean
    state = torch.load(POLICY, weights_only=True)
    room = {"arena_size": [24.0, 24.0], "max_steps": 60, "n_obstacles": [0, 12]}
    room["min_start_goal_distance"] = 10.0  # as examples/quick.yaml
    state["metadata"] = {**state["metadata"], "env_params": room}
    torch.save(state, tmp_path / "small.pt")
    policy = load_policy(tmp_path / "small.pt")
    model = export_policy(policy, tmp_path / "small.onnx").path
    scenario = ROOT / "examples" / "deploy" / "scenario.py"
    seed = evaluation_seeds(3)[2]

    def made(*args: str) -> subprocess.CompletedProcess[str]:
        command = [sys.executable, str(scenario), "--seed", str(seed), *args]
        return subprocess.run(command, capture_output=True, text=True, timeout=600)

    default, own = tmp_path / "default.json", tmp_path / "own.json"
    assert made("--out", str(default)).returncode == 0
    assert made("--policy", str(tmp_path / "small.pt"), "--out", str(own)).returncode == 0
    refused = _run_clean(site, str(DRIVE), str(model), str(default))
    assert refused.returncode != 0
    assert "arena_size_m is [60.0, 60.0], the policy was trained with arena_size [24.0, 24.0]" in (
        refused.stderr
    )
    done = _run_clean(site, str(DRIVE), str(model), str(own))
    assert done.returncode == 0, done.stderr
    (episode,) = run_episodes(policy, [seed], {**room, "n_obstacles": 0}, "navbench/IndoorNav-v0")
    driven = json.loads(done.stdout)
    outcome = "success" if episode.success else "collision" if episode.collision else "timeout"
    assert (driven["outcome"], driven["steps"]) == (outcome, episode.steps)
    bad = made("--obstacles", "-3", "--out", str(tmp_path / "bad.json"))
    assert bad.returncode == 2 and bad.stderr.strip().splitlines() == [
        "error: n_obstacles: must be an integer >= 0 or a (low, high) range, got -3"
    ]
