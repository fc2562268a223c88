"""File formats: format-2 policies record their architecture; format-1 files (navbench 0.1,
made by the code of commit 7f363b5 into tests/data/) still load and give the same numbers.

Two kinds of "the same numbers" (docs/algorithms.md, "What is exact where"):

- *Within one machine*, bit for bit: both sides are computed in the same test run (a format-1
  checkpoint continued straight equals one saved in format 2 on the way and resumed).
- *Against numbers recorded on another machine* (the files in tests/data/ were written on an
  Intel CPU, where torch's MKL kernels use AVX-512; the suite also runs on AMD CPUs with AVX2),
  within the tolerances below: a float32 matrix product sums its terms in an order that depends
  on the CPU's vector width, so the last bits of an action differ. The tolerances are ten or
  more times the differences measured between an Intel Xeon and an AMD EPYC (Zen 2) and orders
  of magnitude below what a wrong layer, activation or squashing would change.
"""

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

#: Actions in [-1, 1] recorded on another CPU. A float32 forward pass of the paper's 2 x 128
#: networks is itself up to 2.6e-6 from the float64 result (measured on these policies), so two
#: CPUs that round differently may disagree by twice that; measured between Intel and AMD:
#: 6.4e-7. A wrong architecture moves actions by more than 1e-2.
ACTION_ATOL = 1e-5
#: Episode returns (sums of rewards of up to +-100) after 60 steps and 129 updates continued on
#: another CPU: |got - recorded| <= RETURN_ATOL + RETURN_RTOL * |recorded|; measured: 4.5e-7.
RETURN_ATOL, RETURN_RTOL = 1e-5, 1e-6
#: Actor weights (|w| < 0.3) after those updates, and observations (in [0, 1]): measured 3e-8
#: and 6e-8 between Intel and AMD.
STATE_ATOL = 1e-6


def _continue(trainer: PopulationTrainer, steps: int) -> list[list]:
    """[agent, episode, length, success, return] of each episode ``steps`` steps finish."""
    records = [r for _ in range(steps) for r in trainer.step()]
    return [[r.agent, r.episode, r.length, int(r.success), r.episode_return] for r in records]


def test_a_format_1_checkpoint_resumes_as_the_old_code_continued_it():
    """Continued on this CPU, the old checkpoint gives the episodes the old code gave on its CPU
    (the same outcomes; returns and weights within the tolerances above)."""
    trainer = PopulationTrainer.from_checkpoint(DATA / "trainer_format1.pt")
    assert trainer.algo == "dl-ddpg" and trainer.population.configs[0].replay_noise_std == 0.05
    got = _continue(trainer, 60)
    expected = torch.load(DATA / "trainer_format1_continued.pt", weights_only=True)
    assert len(got) == len(expected["records"]) > 5
    for mine, theirs in zip(got, expected["records"], strict=True):
        assert mine[:4] == theirs[:4]  # agent, episode, length, success: exactly
        tolerance = RETURN_ATOL + RETURN_RTOL * abs(theirs[4])
        assert abs(mine[4] - theirs[4]) <= tolerance, (mine, theirs)
    assert trainer.population.updates == expected["updates"]
    for a, b in zip(trainer.population.actor.parameters(), expected["actor"], strict=True):
        torch.testing.assert_close(a.detach(), b, rtol=0.0, atol=STATE_ATOL)
    torch.testing.assert_close(
        torch.from_numpy(trainer.obs), expected["obs"], rtol=0.0, atol=STATE_ATOL
    )
    # a policy straight from the old checkpoint
    policy = navbench.load_policy(DATA / "trainer_format1.pt", agent=1)
    assert policy.architecture.sizes == (16, 16, 16, 2) and policy.metadata["seed"] == 4


def test_a_format_1_checkpoint_saved_as_format_2_resumes_bit_for_bit(tmp_path):
    """On one machine the upgrade loses nothing: 30 steps, a format-2 save, a resume and 30 more
    steps give exactly the numbers of 60 steps straight."""
    straight = PopulationTrainer.from_checkpoint(DATA / "trainer_format1.pt")
    first, rest = _continue(straight, 30), _continue(straight, 30)
    interrupted = PopulationTrainer.from_checkpoint(DATA / "trainer_format1.pt")
    assert _continue(interrupted, 30) == first
    path = interrupted.save(tmp_path / "upgraded.pt")
    assert load_checkpoint(path)["format"] == "navbench-trainer/2"
    resumed = PopulationTrainer.from_checkpoint(path)
    assert _continue(resumed, 30) == rest and len(first + rest) > 5
    mine, theirs = straight.population.actor.parameters(), resumed.population.actor.parameters()
    assert all(torch.equal(a, b) for a, b in zip(mine, theirs, strict=True))
    assert np.array_equal(resumed.obs, straight.obs)


@pytest.mark.parametrize("name", ["td3_seed0", "dl-ddpg_seed0", "ddpg_seed0"])
def test_format_1_policies_act_as_before(name):
    """The committed format-1 policies give the actions recorded when they were made (on
    another CPU: within ACTION_ATOL), and the same actions bit for bit when asked twice."""
    recorded = torch.load(DATA / "policy_format1_actions.pt", weights_only=True)
    policy = navbench.load_policy(POLICIES / f"{name}.pt")
    assert load_checkpoint(POLICIES / f"{name}.pt")["format"] == "navbench-policy/1"
    actions = policy(recorded["obs"].numpy())
    np.testing.assert_allclose(actions, recorded[name].numpy(), rtol=0.0, atol=ACTION_ATOL)
    again = navbench.load_policy(POLICIES / f"{name}.pt")(recorded["obs"].numpy())
    assert np.array_equal(again, actions)
    assert policy.architecture.head == "deterministic" and policy.architecture.squash == "tanh"


@pytest.mark.parametrize("algo", ["td3", "sac"])
def test_a_navbench_0_2_checkpoint_resumes_and_its_policy_acts_as_then(algo):
    """Files made by navbench 0.2 (tests/data/make_format2_fixtures.py, on an AMD EPYC): the
    trainer continues with the same episodes, and its policy file gives the same actions (on
    another CPU: within the tolerances above)."""
    trainer = PopulationTrainer.from_checkpoint(DATA / f"trainer_format2_{algo}.pt")
    got = _continue(trainer, 60)
    expected = torch.load(DATA / f"trainer_format2_{algo}_continued.pt", weights_only=True)
    assert len(got) == len(expected["records"]) > 5
    for mine, theirs in zip(got, expected["records"], strict=True):
        assert mine[:4] == theirs[:4]
        assert abs(mine[4] - theirs[4]) <= RETURN_ATOL + RETURN_RTOL * abs(theirs[4])
    assert trainer.population.updates == expected["updates"]
    for a, b in zip(trainer.population.actor_weights(0), expected["actor"], strict=True):
        torch.testing.assert_close(a, b, rtol=0.0, atol=STATE_ATOL)
    torch.testing.assert_close(
        torch.from_numpy(trainer.obs), expected["obs"], rtol=0.0, atol=STATE_ATOL
    )
    policy = navbench.load_policy(DATA / f"policy_format2_{algo}.pt")
    actions = policy(expected["policy_obs"].numpy())
    expected_actions = expected["policy_actions"].numpy()
    np.testing.assert_allclose(actions, expected_actions, rtol=0.0, atol=ACTION_ATOL)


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
