"""File formats: format-2 policies record their architecture; format-1 files (navbench 0.1,
made by the code of commit 7f363b5 into tests/data/) still load and give the same numbers."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

import navbench
from navbench.agents import ALGOS
from navbench.training.checkpoints import load_checkpoint, save_checkpoint
from navbench.training.trainer import PopulationTrainer

DATA = Path(__file__).resolve().parents[1] / "data"
POLICIES = Path(__file__).resolve().parents[2] / "examples" / "paper" / "policies"
ENV = {"arena_size": (24.0, 24.0), "n_obstacles": (0, 12), "min_start_goal_distance": 10.0}


def test_a_format_1_checkpoint_resumes_exactly_as_the_old_code_continued():
    trainer = PopulationTrainer.from_checkpoint(DATA / "trainer_format1.pt")
    assert trainer.algo == "dl-ddpg" and trainer.population.configs[0].replay_noise_std == 0.05
    records = [r for _ in range(60) for r in trainer.step()]
    expected = torch.load(DATA / "trainer_format1_continued.pt", weights_only=True)
    got = [[r.agent, r.episode, r.length, int(r.success), r.episode_return] for r in records]
    assert got == expected["records"] and len(got) > 5
    assert trainer.population.updates == expected["updates"]
    for a, b in zip(trainer.population.actor.parameters(), expected["actor"], strict=True):
        assert torch.equal(a, b)
    assert torch.equal(torch.from_numpy(trainer.obs), expected["obs"])
    # a policy straight from the old checkpoint
    policy = navbench.load_policy(DATA / "trainer_format1.pt", agent=1)
    assert policy.architecture.sizes == (16, 16, 16, 2) and policy.metadata["seed"] == 4


@pytest.mark.parametrize("name", ["td3_seed0", "dl-ddpg_seed0", "ddpg_seed0"])
def test_format_1_policies_act_exactly_as_before(name):
    recorded = torch.load(DATA / "policy_format1_actions.pt", weights_only=True)
    policy = navbench.load_policy(POLICIES / f"{name}.pt")
    assert load_checkpoint(POLICIES / f"{name}.pt")["format"] == "navbench-policy/1"
    assert np.array_equal(policy(recorded["obs"].numpy()), recorded[name].numpy())
    assert policy.architecture.head == "deterministic" and policy.architecture.squash == "tanh"


@pytest.mark.parametrize("algo", ["td3", "sac"])
def test_format_2_policies_record_their_architecture(tmp_path, algo):
    config = ALGOS.get(algo).make_config(hidden=(8, 8), learning_starts=0, buffer_size=64)
    trainer = PopulationTrainer([config], [0], ENV, algo=algo)
    for _ in range(3):
        trainer.step()
    path = trainer.policy(0).save(tmp_path / f"{algo}.pt")
    state = load_checkpoint(path)
    assert state["format"] == "navbench-policy/2"
    head = "gaussian" if algo == "sac" else "deterministic"
    out = 4 if algo == "sac" else 2
    assert state["architecture"] == {
        "kind": "mlp",
        "sizes": [16, 8, 8, out],
        "activation": "relu",
        "head": head,
        "squash": "tanh",
    }
    obs = np.random.default_rng(1).random((7, 16)).astype(np.float32)
    expected = trainer.population.act(torch.from_numpy(obs)[None], explore=False)[0].numpy()
    np.testing.assert_allclose(navbench.load_policy(path)(obs), expected, rtol=1e-6, atol=1e-6)


def test_a_policy_loads_without_the_code_that_trained_it(tmp_path):
    config = ALGOS.get("sac").make_config(hidden=(8, 8), learning_starts=0, buffer_size=64)
    trainer = PopulationTrainer([config], [0], ENV, algo="sac")
    path = trainer.policy(0).save(tmp_path / "sac.pt")
    trainer_code = ("navbench.agents.sac.population", "navbench.agents.td3.population")
    trainer_code += ("navbench.training.trainer",)
    code = (
        "import json, sys, numpy as np, navbench; "
        f"p = navbench.load_policy({str(path)!r}); a = p(np.zeros((2, 16), np.float32)); "
        "print(json.dumps([a.shape[0], sorted(m for m in sys.modules if m.startswith("
        f"{trainer_code!r}))]))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert json.loads(out.stdout) == [2, []]


def test_unknown_architectures_and_files_are_refused(tmp_path):
    bad = tmp_path / "bad.pt"
    weights = [torch.zeros(16, 2), torch.zeros(1, 2)]
    save_checkpoint(
        bad,
        {
            "format": "navbench-policy/2",
            "algo": "x",
            "metadata": {},
            "weights": weights,
            "architecture": {"kind": "transformer", "sizes": [16, 2]},
        },
    )
    with pytest.raises(ValueError, match="unknown kind 'transformer'"):
        navbench.load_policy(bad)
    with pytest.raises(ValueError, match="not a navbench trainer checkpoint"):
        PopulationTrainer.from_checkpoint(bad)


class _Payload:
    """Unpickling this would call a function: weights_only must refuse it."""

    def __reduce__(self):
        return (print, ("this must never run",))


@pytest.mark.parametrize("kind", ["corrupt", "code"])
def test_a_bad_pt_file_gets_one_line_and_no_advice_to_unpickle(tmp_path, capsys, kind):
    from typer.testing import CliRunner

    from navbench.cli import app

    path = tmp_path / f"{kind}.pt"
    if kind == "corrupt":
        path.write_bytes(b"\x80\x02 not a torch file")
    else:
        torch.save({"format": "navbench-policy/1", "weights": _Payload()}, path)
    result = CliRunner().invoke(app, ["evaluate", str(path), "--runs", str(tmp_path / "r")])
    assert result.exit_code == 2
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and "not a navbench policy or checkpoint" in lines[0]
    assert "weights_only" not in result.output and "this must never run" not in result.output
    assert ("would run code" in lines[0]) == (kind == "code")
