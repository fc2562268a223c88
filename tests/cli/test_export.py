"""`navbench export`: a committed policy leaves navbench as ONNX or TorchScript; a bad path, an
architecture navbench cannot run, a seed the file lacks or a missing onnx package is one line
and writes nothing."""

import json
import re
import subprocess
import sys
from pathlib import Path

import onnx
import pytest
import torch
import yaml
from typer.testing import CliRunner

from navbench.cli import app
from tests.tiny_specs import tiny_spec

runner = CliRunner()
ROOT = Path(__file__).resolve().parents[2]
DDPG = ROOT / "examples" / "paper" / "policies" / "ddpg_seed0.pt"


def _one_line(result, message):
    lines = [ln for ln in result.output.splitlines() if ln.strip()]
    assert result.exit_code == 2 and len(lines) == 1, result.output
    assert message in lines[0], result.output


def test_a_committed_paper_policy_exports_to_onnx(tmp_path):
    out = tmp_path / "ddpg.onnx"
    result = runner.invoke(app, ["export", str(DDPG), "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert "matches the policy within" in result.output and "10000 observations" in result.output
    meta = {p.key: p.value for p in onnx.load(out).metadata_props}
    assert meta["navbench.algo"] == "ddpg" and str(DDPG) in meta["navbench.source"]


def test_bad_inputs_are_one_line_and_write_nothing(tmp_path):
    out = tmp_path / "x.onnx"
    _one_line(runner.invoke(app, ["export", "nowhere.pt", "--out", str(out)]), "POLICY: no file")
    strange = tmp_path / "strange.pt"
    state = torch.load(DDPG, weights_only=True)
    state["format"], state["architecture"] = "navbench-policy/2", {"kind": "transformer"}
    torch.save(state, strange)
    result = runner.invoke(app, ["export", str(strange), "--out", str(out)])
    _one_line(result, "unknown kind 'transformer'")
    result = runner.invoke(app, ["export", str(DDPG), "--seed", "7", "--out", str(out)])
    _one_line(result, "--seed:")
    result = runner.invoke(app, ["export", str(DDPG), "--format", "tflite", "--out", str(out)])
    _one_line(result, "--format: expected one of onnx, torchscript")
    pt = tmp_path / "x.pt"  # an ONNX file named .pt: was written as asked, and could not load
    result = runner.invoke(app, ["export", str(DDPG), "--format", "onnx", "--out", str(pt)])
    _one_line(result, "--out: x.pt names a TorchScript file; with --format onnx name it x.onnx")
    assert not pt.exists()
    result = runner.invoke(app, ["export", str(DDPG), "--format", "torchscript", "--out", str(out)])
    _one_line(result, "--out: x.onnx names an ONNX file; with --format torchscript name it x.pt")
    (tmp_path / "afile").write_text("")  # a file where the folder should be: was a traceback
    result = runner.invoke(app, ["export", str(DDPG), "--out", str(tmp_path / "afile" / "x.onnx")])
    _one_line(result, f"--out: cannot write in {tmp_path / 'afile'} (Not a directory)")
    result = runner.invoke(app, ["export", str(DDPG), "--out", str(tmp_path)])  # a folder
    _one_line(result, f"--out: {tmp_path} is a folder; give --out a file name")
    assert not out.exists()


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"env": "CartPole-v1"}, "env: CartPole-v1 is not one of navbench's worlds"),
        ({"env": "Foo-v0"}, "unknown environment 'Foo-v0'"),
        ({"env_params": {"n_rays": 1}}, "n_rays: must be an integer >= 2, got 1"),
    ],
)
def test_a_policy_whose_metadata_names_a_world_that_cannot_be_built_is_one_line(
    tmp_path, change, message
):
    state = torch.load(DDPG, weights_only=True)
    state["metadata"] = {**state["metadata"], **change}
    torch.save(state, tmp_path / "edited.pt")
    out = tmp_path / "x.onnx"
    result = runner.invoke(app, ["export", str(tmp_path / "edited.pt"), "--out", str(out)])
    _one_line(result, "POLICY: the world its metadata names cannot be built: " + message)
    assert not out.exists()


def test_a_policy_whose_map_moved_is_told_what_export_needs(tmp_path):
    """Seen in a walk: the line said to give a map YAML's path, which export has no option for."""
    state = torch.load(DDPG, weights_only=True)
    where = {"env": "navbench/IndoorNavMap-v0", "env_params": {"map": "nowhere.yaml"}}
    state["metadata"] = {**state["metadata"], **where}
    torch.save(state, tmp_path / "moved.pt")
    out = tmp_path / "x.onnx"
    result = runner.invoke(app, ["export", str(tmp_path / "moved.pt"), "--out", str(out)])
    _one_line(result, "POLICY: its world's map cannot be read (nowhere.yaml: no such map file)")
    assert "put the map back where its path leads" in result.output
    assert "give a map YAML" not in result.output and not out.exists()


def test_a_missing_policy_is_named_as_given(tmp_path):
    """Export renames evaluate's TARGET to its POLICY: in the path too, once."""
    gone = tmp_path / "TARGET.pt"
    result = runner.invoke(app, ["export", str(gone), "--out", str(tmp_path / "x.onnx")])
    _one_line(result, f"POLICY: no file {gone}")


def test_a_policy_whose_map_draws_no_episodes_is_one_line(tmp_path):
    """The world builds, but its first reset draws no start and goal (a map too small)."""
    state = torch.load(DDPG, weights_only=True)
    params = {"map": "tb3-sandbox", "spawn_clearance": 0.0, "min_start_goal_distance": 6.4}
    state["metadata"] = {**state["metadata"], "env": "navbench/IndoorNavMap-v0"}
    state["metadata"]["env_params"] = params
    torch.save(state, tmp_path / "edited.pt")
    out = tmp_path / "x.onnx"
    result = runner.invoke(app, ["export", str(tmp_path / "edited.pt"), "--out", str(out)])
    _one_line(result, "POLICY: its world draws no episodes: ")
    assert "256 draws found no start and goal 6.4 m apart" in result.output
    assert not out.exists()


def test_a_default_export_path_that_is_a_folder_names_out(tmp_path):
    (tmp_path / "export" / "ddpg.onnx").mkdir(parents=True)
    result = runner.invoke(app, ["export", str(DDPG), "--runs", str(tmp_path)])
    _one_line(result, f"--out: {tmp_path / 'export' / 'ddpg.onnx'} is a folder; give --out a file")


def test_a_missing_onnx_package_is_one_line(tmp_path):
    out = tmp_path / "x.onnx"
    hide_onnx = "import sys; sys.modules['onnx'] = None; from navbench.cli import main; main()"
    command = [sys.executable, "-c", hide_onnx, "export", str(DDPG), "--out", str(out)]
    done = subprocess.run(command, capture_output=True, text=True, timeout=300)
    lines = [ln for ln in (done.stdout + done.stderr).splitlines() if ln.strip()]
    assert done.returncode == 2 and len(lines) == 1, lines
    assert "the onnx package is not installed; pip install 'navbench[deploy]'" in lines[0]
    assert not out.exists()


def test_a_training_runs_seed_exports_with_its_run_as_the_source(tmp_path):
    spec = tmp_path / "tiny.yaml"
    spec.write_text(yaml.safe_dump(tiny_spec(4, 0, 2, "export-test")))
    runs = tmp_path / "runs"
    result = runner.invoke(app, ["train", str(spec), "--runs", str(runs), "-q"])
    assert result.exit_code == 0, result.output
    run = re.search(r"finished MLflow run (\w+)", result.output)[1]
    out = tmp_path / "seed1.onnx"
    args = ["export", "latest", "--seed", "1", "--runs", str(runs), "--out", str(out)]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    meta = {p.key: p.value for p in onnx.load(out).metadata_props}
    assert meta["navbench.source"] == f"{run} (seed 1)" and meta["navbench.seed"] == "1"
    layout = json.loads(meta["navbench.layout"])
    assert layout["goal_scale_m"] == pytest.approx(24.0 * 2**0.5)  # the run's 24 m room


def test_the_format_follows_the_out_name_when_left_out(tmp_path):
    """``--out td3.pt`` without ``--format`` wrote ONNX into a file named .pt."""
    result = runner.invoke(app, ["export", str(DDPG), "--out", str(tmp_path / "ddpg.pt")])
    assert result.exit_code == 0 and result.output.startswith("torchscript: "), result.output
    module = torch.jit.load(tmp_path / "ddpg.pt", _extra_files={"navbench/algo": ""})
    assert module(torch.zeros(3, 16)).shape == (3, 2)


def test_an_export_given_where_a_policy_goes_is_named_as_an_export(tmp_path):
    """Seen in a walk: exporting or evaluating a TorchScript or ONNX export printed torch's
    warning about TorchScript archives and 'not a navbench policy or checkpoint (unreadable)'."""
    for name in ("x.pt", "x.onnx"):
        made = runner.invoke(app, ["export", str(DDPG), "--out", str(tmp_path / name)])
        assert made.exit_code == 0, made.output
    kinds = {"x.pt": "a TorchScript module", "x.onnx": "an ONNX model"}
    for name, kind in kinds.items():
        for command in (["export", str(tmp_path / name)], ["evaluate", str(tmp_path / name)]):
            result = runner.invoke(app, [*command, "--out", str(tmp_path / "again")])
            _one_line(result, f"{tmp_path / name}: {kind}, an export that navbench does not run")
            assert "policy file (.pt) it was exported from" in result.output
