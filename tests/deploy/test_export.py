"""Exported policies: ONNX Runtime and TorchScript act as the navbench policy does, the files
carry their metadata and a dynamic batch axis, and a failed check writes nothing."""

import json
import warnings
import zipfile
from pathlib import Path

import numpy as np
import onnx
import onnxruntime
import pytest
import torch

from navbench import load_policy
from navbench.deploy import export as export_module
from navbench.deploy import export_policy, observation_layout
from navbench.deploy.export import ExportError, episode_observations
from navbench.deploy.layout import ObservationLayout
from navbench.deploy.scan import scan_observation

ROOT = Path(__file__).resolve().parents[2]
TD3 = ROOT / "examples" / "paper" / "policies" / "td3_seed0.pt"
SAC_MAP = ROOT / "examples" / "maps" / "results" / "policies" / "sac-depot-train" / "sac_seed0.pt"


@pytest.fixture(scope="module")
def td3():
    return load_policy(TD3)


@pytest.fixture(scope="module")
def fresh(td3):
    """Observations of episodes other than the export's own check (other robots, later)."""
    return episode_observations(td3, count=10_000, robots=50, seed_base=4_100_000_000)


def test_onnx_export_acts_as_the_policy_at_any_batch_size(td3, fresh, tmp_path):
    result = export_policy(td3, tmp_path / "td3.onnx", "onnx", source="test")
    assert result.checked == 10_000 and result.max_abs_diff <= 1e-5
    model = onnx.load(result.path)
    assert max(o.version for o in model.opset_import if o.domain in ("", "ai.onnx")) >= 17
    (obs_input,) = model.graph.input
    dims = obs_input.type.tensor_type.shape.dim
    assert obs_input.name == "obs" and dims[0].dim_param and dims[1].dim_value == 16
    assert [o.name for o in model.graph.output] == ["action"]
    session = onnxruntime.InferenceSession(str(result.path), providers=["CPUExecutionProvider"])
    for batch in (1, 7, len(fresh)):
        (action,) = session.run(["action"], {"obs": fresh[:batch]})
        assert action.shape == (batch, 2)
        np.testing.assert_allclose(action, td3(fresh[:batch]), rtol=0, atol=1e-5)


def test_the_onnx_file_says_what_it_reads_and_does(td3, tmp_path):
    path = export_policy(td3, tmp_path / "td3.onnx", "onnx", source="run abc").path
    meta = {p.key: p.value for p in onnx.load(path).metadata_props}
    assert meta["navbench.algo"] == "td3" and meta["navbench.source"] == "run abc"
    assert meta["navbench.env"] == "navbench/IndoorNav-v0"
    layout = json.loads(meta["navbench.layout"])
    expected = observation_layout("IndoorNav-v0")
    assert layout["sensor_range_m"] == 10.0 and layout["max_speed_mps"] == expected.max_speed_mps
    assert len(layout["ray_angles_rad"]) == 12 and len(layout["observation"]) == 4
    assert json.loads(meta["navbench.architecture"])["sizes"] == [16, 128, 128, 2]
    assert meta["navbench.navbench_version"]


def test_torchscript_export_acts_as_the_policy_and_carries_the_metadata(td3, fresh, tmp_path):
    result = export_policy(td3, tmp_path / "td3.pt", "torchscript")
    extra = {"navbench/layout": "", "navbench/algo": ""}
    with warnings.catch_warnings():  # torch deprecates TorchScript; robots still load it
        warnings.simplefilter("ignore", DeprecationWarning)
        module = torch.jit.load(str(result.path), _extra_files=extra)
    action = module(torch.as_tensor(fresh)).detach().numpy()
    np.testing.assert_allclose(action, td3(fresh), rtol=0, atol=1e-5)
    assert extra["navbench/algo"] == b"td3"  # extra files come back as bytes
    assert json.loads(extra["navbench/layout"])["sensor_range_m"] == 10.0
    assert zipfile.is_zipfile(result.path)
    # the layout from the file alone, as TorchScript gives it (bytes: a walk's TypeError)
    layout = ObservationLayout.from_metadata(extra["navbench/layout"])
    assert layout == observation_layout("navbench/IndoorNav-v0")  # the paper policy's world
    scan = (np.full(360, 5.0), -np.pi, np.pi / 180, 12.0)
    obs = scan_observation(extra["navbench/layout"], *scan, (3.0, 1.0), 0.5)
    assert obs.shape == (layout.obs_dim,)


def test_sacs_export_is_its_mean_action_on_its_map(tmp_path):
    sac = load_policy(SAC_MAP)
    assert sac.architecture.head == "gaussian"
    result = export_policy(sac, tmp_path / "sac.onnx")
    session = onnxruntime.InferenceSession(str(result.path), providers=["CPUExecutionProvider"])
    obs = episode_observations(sac, count=500, robots=10)
    (first,) = session.run(["action"], {"obs": obs})
    (second,) = session.run(["action"], {"obs": obs})
    np.testing.assert_array_equal(first, second)  # deterministic: the mean, no sampling
    np.testing.assert_allclose(first, sac(obs), rtol=0, atol=1e-5)
    meta = {p.key: p.value for p in onnx.load(result.path).metadata_props}
    assert json.loads(meta["navbench.env_params"])["map"] == "depot"
    assert json.loads(meta["navbench.layout"])["goal_scale_m"] == 50.0


def test_an_export_that_does_not_match_is_refused_and_nothing_is_written(
    td3, tmp_path, monkeypatch
):
    monkeypatch.setattr(export_module, "TOLERANCE", -1.0)  # no export can pass
    target = tmp_path / "td3.onnx"
    with pytest.raises(ExportError, match=r"differs from the policy by up to .* not written"):
        export_policy(td3, target, "onnx")
    assert list(tmp_path.iterdir()) == []


def test_the_python_export_takes_its_format_from_the_name_as_the_command_does(td3, tmp_path):
    """Seen in a walk: export_policy(policy, "x.pt") wrote ONNX into a .pt file, and a path in
    place of a policy was an AttributeError."""
    observations = episode_observations(td3, count=200, robots=20)
    result = export_policy(td3, tmp_path / "x.pt", observations=observations)
    assert result.format == "torchscript" and zipfile.is_zipfile(result.path)
    upper = export_policy(td3, tmp_path / "u.onnx", "ONNX", observations=observations)
    assert upper.format == "onnx"  # as --out x.ONNX is (a walk's --format ONNX was refused)
    with pytest.raises(ExportError, match=r"y\.pt names a TorchScript file; with --format onnx"):
        export_policy(td3, tmp_path / "y.pt", "onnx", observations=observations)
    assert not (tmp_path / "y.pt").exists()
    from_file = export_policy(TD3, tmp_path / "z.onnx", observations=observations)
    assert from_file.format == "onnx"
    meta = {p.key: p.value for p in onnx.load(from_file.path).metadata_props}
    assert meta["navbench.source"] == str(TD3)
    sac = export_policy(SAC_MAP, tmp_path / "sac.onnx", observations=None)  # names its room
    sac_meta = {p.key: p.value for p in onnx.load(sac.path).metadata_props}
    sac_note = sac_meta["navbench.env_params_note"]  # the people's parameters came later
    assert "n_pedestrians" in sac_note and "arena_size" not in sac_note
    with pytest.raises(ExportError, match=r"^POLICY: .*nowhere\.pt: "):
        export_policy(tmp_path / "nowhere.pt", tmp_path / "n.onnx")


def test_a_policy_naming_a_few_parameters_exports_them_with_the_rest_filled(td3, tmp_path):
    """A review's case: a policy saved from Python with a partial env_params exported only
    those, so drive.py's room check checked nothing."""
    import copy

    partial = copy.copy(td3)
    partial.metadata = {**td3.metadata, "env_params": {"n_obstacles": [100, 200]}}
    observations = episode_observations(td3, count=200, robots=20)
    result = export_policy(partial, tmp_path / "p.onnx", observations=observations)
    meta = {p.key: p.value for p in onnx.load(result.path).metadata_props}
    params = json.loads(meta["navbench.env_params"])
    assert params["n_obstacles"] == [100, 200] and params["arena_size"] == [60.0, 60.0]
    note = meta["navbench.env_params_note"]
    assert "arena_size" in note and "n_obstacles" not in note
