"""Replay buffers, and DL-DDPG's perturbation at insert time."""

import copy

import pytest
import torch

from navbench.agents.common import replay as replay_module
from navbench.agents.common.replay import PopulationReplay

OBS, ACT = 16, 2


def _transitions(k, m, seed=0):
    g = torch.Generator().manual_seed(seed)
    return (
        torch.rand(k, m, OBS, generator=g),
        2 * torch.rand(k, m, ACT, generator=g) - 1,
        torch.randn(k, m, generator=g),
        torch.rand(k, m, OBS, generator=g),
        (torch.rand(k, m, generator=g) < 0.5).float(),
    )


def _replay(k, capacity, stds, seed=0):
    gens = [torch.Generator().manual_seed(seed + i) for i in range(k)]
    return PopulationReplay(k, capacity, OBS, ACT, gens, stds)


def test_dl_ddpg_perturbs_s_and_next_s_with_the_requested_std():
    std = 0.05
    replay = _replay(2, 5000, [std, 0.0])
    obs, act, rew, nxt, done = _transitions(2, 5000)
    replay.add(obs, act, rew, nxt, done)
    for stored, raw in ((replay.obs, obs), (replay.next_obs, nxt)):
        diff = stored[0] - raw[0]
        assert diff.mean().abs() < 4 * std / (diff.numel() ** 0.5)
        assert diff.std().item() == pytest.approx(std, rel=0.02)
        # agent 1 has no perturbation: stored exactly
        assert torch.equal(stored[1], raw[1])
    # s and s' get independent noise
    corr = torch.corrcoef(
        torch.stack([(replay.obs[0] - obs[0]).flatten(), (replay.next_obs[0] - nxt[0]).flatten()])
    )[0, 1]
    assert abs(corr) < 0.02
    assert torch.equal(replay.action[0], act[0])
    assert torch.equal(replay.reward[0], rew[0])
    assert torch.equal(replay.done[0], done[0])


def test_zero_noise_stores_exactly_what_ddpg_stores():
    a = _replay(1, 100, [0.0])
    b = _replay(1, 100, [0.0], seed=99)  # generators differ: nothing may be drawn at insert
    t = _transitions(1, 40)
    a.add(*t)
    b.add(*t)
    for name in ("obs", "next_obs", "action", "reward", "done"):
        assert torch.equal(getattr(a, name), getattr(b, name))


def test_circular_overwrite_and_sampling_bounds():
    replay = _replay(1, 10, [0.0])
    for step in range(4):
        obs = torch.full((1, 3, OBS), float(step))
        replay.add(
            obs, torch.zeros(1, 3, ACT), torch.full((1, 3), float(step)), obs, torch.zeros(1, 3)
        )
    assert replay.size == 10 and replay.position == 2
    # step 3 wrote slots 9, 0, 1 (overwriting two of step 0's)
    assert replay.reward[0].tolist() == [3, 3, 0, 1, 1, 1, 2, 2, 2, 3]
    obs, _, rew, _, _ = replay.sample(500)
    assert obs.shape == (1, 500, OBS) and set(rew[0].tolist()) == {0.0, 1.0, 2.0, 3.0}


def test_each_agent_samples_from_its_own_stream():
    t = _transitions(3, 50)
    full = _replay(3, 100, [0.0, 0.0, 0.0], seed=10)
    full.add(*t)
    lone = PopulationReplay(1, 100, OBS, ACT, [torch.Generator().manual_seed(11)], [0.0])
    lone.add(*(x[1:2] for x in t))
    a = full.sample(32)
    b = lone.sample(32)
    for x, y in zip(a, b, strict=True):
        assert torch.equal(x[1], y[0])


def test_state_round_trip():
    replay = _replay(2, 20, [0.1, 0.0])
    replay.add(*_transitions(2, 7))
    copy = _replay(2, 20, [0.1, 0.0])
    copy.load_state_dict(replay.state_dict())
    for name in ("obs", "next_obs", "action", "reward", "done"):
        assert torch.equal(getattr(copy, name), getattr(replay, name))
    assert (copy.size, copy.position) == (7, 7)


def test_the_compiled_gather_samples_what_index_select_samples():

    replay = _replay(3, 50, [0.0] * 3)
    for step in range(3):  # 60 transitions into 50 slots: the buffer has wrapped
        replay.add(*_transitions(3, 20, seed=step))
    twin = copy.deepcopy(replay)
    got = replay.sample(33)
    twin._gather_compiled = False  # index_select's path
    want = twin.sample(33)
    for a, b in zip(got, want, strict=True):
        assert a.shape == b.shape and a.is_contiguous() and torch.equal(a, b)


def test_a_copied_buffer_samples_its_own_transitions():
    """The compiled gather's numpy views are the original's buffers: a deep copy makes its
    own, so transitions added to the copy are what the copy samples."""
    replay = _replay(1, 8, [0.0])
    replay.add(*_transitions(1, 8))
    replay.sample(4)  # the views exist now
    twin = copy.deepcopy(replay)
    fresh = _transitions(1, 8, seed=5)
    twin.add(*fresh)
    obs = twin.sample(16)[0]
    stored = {tuple(row.tolist()) for row in fresh[0][0]}
    assert all(tuple(row.tolist()) in stored for row in obs[0])


def test_a_buffer_with_fewer_streams_than_agents_samples_as_index_select_does():
    """The compiled gather indexes one row of draws per agent; a buffer built with one stream
    for two agents (the old code broadcast its draws) keeps index_select's path."""
    replay = PopulationReplay(2, 10, OBS, ACT, [torch.Generator().manual_seed(0)], [0.0, 0.0])
    replay.add(*_transitions(2, 10))
    twin = copy.deepcopy(replay)
    got = replay.sample(4)
    twin._gather_compiled = False
    for a, b in zip(got, twin.sample(4), strict=True):
        assert a.shape[:2] == (2, 4) and torch.equal(a, b)


def test_the_compiled_scatter_stores_what_slice_assignment_stores(monkeypatch):
    """Steps of 20 transitions into 50 slots wrap around (the third step); a strided source
    (every other transition of a bigger batch, the second step) takes the slice assignment,
    and both store the same."""
    compiled, sliced = _replay(3, 50, [0.0] * 3), _replay(3, 50, [0.0] * 3)
    sliced._gather_compiled = False  # the slice assignments' path
    scatter, calls = replay_module._scatter, []
    monkeypatch.setattr(replay_module, "_scatter", lambda *a: calls.append(scatter(*a)))
    for step in range(4):
        batch = _transitions(3, 20, seed=step)
        if step == 1:
            batch = tuple(t.repeat_interleave(2, dim=1)[:, ::2] for t in _transitions(3, 20, 9))
        compiled.add(*batch)
        sliced.add(*batch)
    for name in ("obs", "next_obs", "action", "reward", "done"):
        assert torch.equal(getattr(compiled, name), getattr(sliced, name))
    assert (compiled.position, compiled.size) == (sliced.position, sliced.size) == (30, 50)
    assert len(calls) == 3  # every packed step of the compiled buffer, the strided one not
