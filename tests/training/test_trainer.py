"""The trainer: exact resume, agent independence, policies."""

import os
import subprocess
import sys

import numpy as np
import pytest
import torch

import navbench
from navbench.agents import ALGOS
from navbench.training.checkpoints import load_checkpoint
from navbench.training.trainer import PopulationTrainer

ENV = {
    "arena_size": (24.0, 24.0),
    "n_obstacles": (0, 12),
    "min_start_goal_distance": 10.0,
    "max_steps": 40,
    "sensor_noise_std": 0.02,
}
SMALL = {"hidden": (16, 16), "learning_starts": 64, "batch_size": 16, "buffer_size": 500}


def _trainer(seeds, algo="td3", robots=2):
    cfg = ALGOS.get(algo).make_config(**SMALL)
    return PopulationTrainer([cfg] * len(seeds), seeds, ENV, robots_per_agent=robots, algo=algo)


def _steps(trainer, n):
    records = []
    for _ in range(n):
        records.extend(trainer.step())
    return records


def _weights(trainer):
    state = trainer.population.state_dict()
    names = ("actor", "critic", "actor_target", "critic_target")
    return [t for name in names if name in state for t in state[name]] + (
        [state["log_alpha"]] if "log_alpha" in state else []
    )


@pytest.mark.parametrize("algo", ["td3", "dl-ddpg", "sac", "dl-sac"])
def test_save_restore_continue_equals_an_uninterrupted_run(tmp_path, algo):
    straight = _trainer([3, 4], algo)
    first = _steps(straight, 120)
    rest = _steps(straight, 120)

    interrupted = _trainer([3, 4], algo)
    assert _steps(interrupted, 120) == first
    path = interrupted.save(tmp_path / "ckpt.pt")
    del interrupted
    resumed = PopulationTrainer.from_checkpoint(path)
    assert _steps(resumed, 120) == rest
    for a, b in zip(_weights(straight), _weights(resumed), strict=True):
        assert torch.equal(a, b)
    assert resumed.population.updates == straight.population.updates > 0
    assert np.array_equal(resumed.obs, straight.obs)


def test_checkpoints_load_with_weights_only(tmp_path):
    path = _trainer([1]).save(tmp_path / "c.pt")
    torch.load(path, weights_only=True)  # raises if the file needed to unpickle code
    assert load_checkpoint(path)["format"] == "navbench-trainer/2"


def test_an_agent_learns_the_same_alone_or_in_a_population():
    together = _trainer([5, 7, 9])
    alone = _trainer([7])
    rec_together = [r for r in _steps(together, 150) if r.seed == 7]
    rec_alone = _steps(alone, 150)

    def strip(recs):
        return [(r.episode, r.length, r.success, round(r.episode_return, 9)) for r in recs]

    assert strip(rec_together) == strip(rec_alone) and len(rec_alone) > 5
    assert together.population.updates > 50
    for a, b in zip(
        together.population.actor.parameters(), alone.population.actor.parameters(), strict=True
    ):
        torch.testing.assert_close(a[1], b[0], rtol=1e-5, atol=1e-6)


def test_budget_snapshot_and_policies(tmp_path):
    trainer = _trainer([2, 8], robots=1)
    reported = []
    assert trainer.run(6, callback=reported.extend)
    assert sorted((r.agent, r.episode) for r in reported) == [
        (a, e) for a in (0, 1) for e in range(1, 7)
    ]
    # agent results are their snapshot at the budget, not the weights after extra steps
    assert set(trainer.final_actor) == {0, 1}
    policy = trainer.policy(0)
    path = policy.save(tmp_path / "td3_seed2.pt")
    loaded = navbench.load_policy(path)
    obs = np.random.default_rng(0).random((5, 16)).astype(np.float32)
    assert np.array_equal(loaded(obs), policy(obs))
    assert loaded(obs).shape == (5, 2) and np.abs(loaded(obs)).max() <= 1.0
    assert loaded.algo == "td3" and loaded.metadata["seed"] == 2
    assert all(w.device.type == "cpu" for w in loaded.weights)  # whatever trained it
    # an agent retires at its budget: no episode past it is driven, let alone reported
    assert trainer.progress.episodes == [6, 6]
    assert [trainer.policy(a).metadata["episodes"] for a in (0, 1)] == [6, 6]
    # the same policy straight from a trainer checkpoint
    ckpt = trainer.save(tmp_path / "trainer.pt")
    assert np.array_equal(navbench.load_policy(ckpt, agent=0)(obs), policy(obs))
    with pytest.raises(ValueError, match="agent"):
        navbench.load_policy(ckpt, agent=5)


def test_load_policy_rejects_other_files(tmp_path):
    bad = tmp_path / "x.pt"
    torch.save({"hello": 1}, bad)
    with pytest.raises(ValueError, match="neither a navbench policy"):
        navbench.load_policy(bad)
    junk = tmp_path / "junk.pt"
    junk.write_bytes(b"not a checkpoint")
    with pytest.raises(ValueError, match="not a navbench policy or checkpoint"):
        navbench.load_policy(junk)


@pytest.mark.parametrize("algo", ["td3", "sac"])
def test_retired_agents_stop_and_the_others_continue_unchanged(algo):
    budget = 8
    population = _trainer([3, 4, 5], algo=algo)
    reported = []
    positions = {}

    def watch(records):
        reported.extend(records)
        if len(population.active) < 3 and not positions:  # just after the first retirement
            retired = next(a for a in range(3) if a not in population.active)
            rows = [2 * retired, 2 * retired + 1]
            positions[retired] = population.env.core.position[rows].copy()

    assert population.run(budget, callback=watch)
    assert population.population.agents < 3  # the population shrank as agents finished
    (retired, before) = next(iter(positions.items()))
    rows = [2 * retired, 2 * retired + 1]
    assert np.array_equal(population.env.core.position[rows], before)  # its robots stopped
    assert all(budget <= e <= budget + 1 for e in population.progress.episodes)  # 2 robots
    for agent, seed in enumerate([3, 4, 5]):
        lone = _trainer([seed], algo=algo)
        alone = []
        assert lone.run(budget, callback=alone.extend)
        mine = [(r.episode, r.episode_return, r.length) for r in reported if r.agent == agent]
        assert mine == [(r.episode, r.episode_return, r.length) for r in alone]
        for a, b in zip(population.policy(agent).weights, lone.policy(0).weights, strict=True):
            assert torch.equal(a, b)


def test_a_checkpoint_taken_after_a_retirement_resumes_exactly(tmp_path):
    budget = 6
    straight = _trainer([3, 4, 5])
    assert straight.run(budget)
    interrupted = _trainer([3, 4, 5])
    assert not interrupted.run(budget, should_stop=lambda: len(interrupted.active) < 3)
    resumed = PopulationTrainer.from_checkpoint(interrupted.save(tmp_path / "t.pt"))
    assert resumed.active == interrupted.active and resumed.population.agents < 3
    assert resumed.run(budget)
    assert resumed.progress.vector_steps == straight.progress.vector_steps
    for agent in range(3):
        for a, b in zip(resumed.policy(agent).weights, straight.policy(agent).weights, strict=True):
            assert torch.equal(a, b)


def test_a_trainer_with_retired_agents_keeps_its_budget(tmp_path):
    trainer = _trainer([3, 4, 5])
    assert not trainer.run(4, should_stop=lambda: len(trainer.active) < 3)
    with pytest.raises(ValueError, match="retired at their budget of 4") as refused:
        trainer.run(8)
    # the README's `trainer.save(...)` then `.from_checkpoint(...).run(more)`: the error says
    # how to go on (seen: it only said the agents had retired)
    assert "continue a checkpoint saved before any agent reached its budget" in str(refused.value)
    state = trainer.state_dict()
    with pytest.raises(ValueError, match="load it into a new trainer"):
        trainer.load_state_dict(state)
    assert trainer.run(4)  # the same budget goes on


def test_a_checkpoint_saved_before_any_agent_retired_takes_a_larger_budget(tmp_path):
    straight = _trainer([3, 4, 5])
    assert straight.run(8)
    early = _trainer([3, 4, 5])
    assert not early.run(4, should_stop=lambda: max(early.progress.episodes) >= 3)
    more = PopulationTrainer.from_checkpoint(early.save(tmp_path / "early.pt"))
    assert more.run(8)  # the budget of 4 was never reached: 8 is what it trains to
    for agent in range(3):
        for a, b in zip(more.policy(agent).weights, straight.policy(agent).weights, strict=True):
            assert torch.equal(a, b)


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="one CPU: one thread either way")
def test_a_one_thread_run_keeps_one_thread_once_the_env_kernels_start():
    """numba's OpenMP pool, started by the env's first kernel call, set OpenMP's (torch's)
    thread count to all cores: a one-thread training ran two, and two campaign workers four."""
    script = (
        "import torch\n"
        "from navbench.training.trainer import PopulationTrainer, configure_torch_threads\n"
        "from navbench.agents import ALGOS\n"
        "configure_torch_threads(1)\n"
        "config = ALGOS.get('td3').make_config(learning_starts=8)\n"
        "trainer = PopulationTrainer([config], [0], {'n_obstacles': 20}, algo='td3')\n"
        "for _ in range(12):\n"
        "    trainer.step()\n"
        "print(torch.get_num_threads())\n"
    )
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split()[-1] == "1"
