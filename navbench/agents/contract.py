"""What navbench needs from a learning algorithm beyond its method names, and a check of it:
the counterpart of :mod:`navbench.envs.contract` for :class:`~navbench.agents.interface.Population`.

:func:`check_population` builds the algorithm's population on random observations (no env, no
tracking) and checks, before a training starts, what would otherwise fail only later:

- each agent's ``actor_weights`` have the layout its ``architecture`` says (``W`` of shape
  ``(in, out)``, ``b`` of ``out`` values) and, run as a policy file runs them, act as the
  population's own deterministic actions do;
- agent ``k`` of a population acts and learns as a lone agent with the same seed and config
  does, step after step (every random draw from its own seed's streams; to float rounding,
  :data:`LEARNED_ATOL`);
- ``state_dict`` holds only what a safe torch file can (tensors, numbers, strings, lists,
  dicts), and a population restored from it continues exactly as the original.
"""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Any

import torch

#: Steps of random transitions the check plays (acting, storing, learning).
CHECK_STEPS = 4
#: Robots per agent in the check.
CHECK_ROBOTS = 3
#: How far agent 1 of a pair may act or learn from a lone agent in the check's few updates: a matrix
#: product of one stacked row can take another kernel than one of two (seen on an AMD EPYC for
#: DDPG's 128 -> 1 critic output: 1e-8 after 3 updates), while agents that share a random
#: stream or a batch differ by far more.
LEARNED_ATOL = 1e-5


class PopulationContractError(ValueError):
    """A learning algorithm's population does not do what navbench needs; one line says what."""


def check_population(name: str, config: Any, obs_dim: int, act_dim: int) -> None:
    """Raise :class:`PopulationContractError` (one line naming the first fault) unless the
    registered algorithm ``name``, with ``config`` for every agent, meets the contract above."""
    from navbench.agents import ALGOS

    spec = ALGOS.get(name)
    small = small_config(config)

    def build(seeds: list[int]) -> Any:
        return spec.build_population([small] * len(seeds), seeds, obs_dim, act_dim)

    def fail(what: str) -> PopulationContractError:
        return PopulationContractError(
            f"algo.name: {name}'s population does not meet navbench's population contract "
            f"(docs/algorithms.md): {what}"
        )

    try:
        pair, lone = build([11, 23]), build([23])
        _check_weights(pair, obs_dim, fail)
        generator = torch.Generator().manual_seed(0)
        for step in range(CHECK_STEPS):
            obs = torch.rand((2, CHECK_ROBOTS, obs_dim), generator=generator)
            both, alone = pair.act(obs, explore=True), lone.act(obs[1:], explore=True)
            if not torch.allclose(both[1:], alone, rtol=0.0, atol=LEARNED_ATOL):
                raise fail(f"agent 1 acts differently from a lone agent with its seed ({step})")
            _store_and_learn([pair, lone], obs, both, generator)
        if not all(torch.allclose(a, b, rtol=0.0, atol=LEARNED_ATOL) for a, b in zip(
            pair.actor_weights(1), lone.actor_weights(0), strict=True
        )):  # fmt: skip
            raise fail("agent 1 learns differently from a lone agent with its seed")
        _check_state_round_trip(pair, build, obs_dim, fail)
    except PopulationContractError:
        raise
    except Exception as error:  # a plugin's own failure, told in one line
        raise fail(f"{type(error).__name__}: {error}") from None


#: What the check changes in a config that has these fields, so that learning starts within
#: its few steps and its replay stays small (the networks stay as configured).
SMALL = {"learning_starts": 4, "batch_size": 4, "buffer_size": 64}


def small_config(config: Any) -> Any:
    """``config`` with :data:`SMALL`'s values for the fields it has (a pydantic model)."""
    fields = getattr(type(config), "model_fields", {})
    update = {key: value for key, value in SMALL.items() if key in fields}
    return config.model_copy(update=update) if update else config


def _check_weights(population: Any, obs_dim: int, fail: Any) -> None:
    """The actor weights have the architecture's layout and act as the population does."""
    from navbench.agents.policy import Policy

    arch = population.architecture
    for agent in range(2):
        weights = population.actor_weights(agent)
        shapes = [tuple(w.shape) for w in weights]
        expected = [(a, b) for a, b in zip(arch.sizes, arch.sizes[1:], strict=False)]
        got = shapes[::2]
        if got != expected:
            raise fail(
                f"actor_weights({agent}) has matrices of shapes {got}, its architecture needs "
                f"{expected} (W as (in, out))"
            )
        obs = torch.rand((1, 5, obs_dim), generator=torch.Generator().manual_seed(agent))
        own = population.act(obs.expand(2, -1, -1).contiguous(), explore=False)[agent]
        policy = Policy(weights, "check", {}, arch)
        if not torch.allclose(torch.from_numpy(policy(obs[0].numpy())), own, atol=1e-5):
            raise fail(
                f"actor_weights({agent}) run as its architecture says do not give the "
                "population's deterministic actions (a transposed or reordered layer?)"
            )


def _store_and_learn(pops: list[Any], obs: torch.Tensor, act: torch.Tensor, gen: Any) -> None:
    """Store one random transition per robot in each population (the lone one gets agent 1's
    rows) and let it learn."""
    reward = torch.rand(obs.shape[:2], generator=gen)
    next_obs = torch.rand(obs.shape, generator=gen)
    done = (torch.rand(obs.shape[:2], generator=gen) < 0.2).float()
    for pop in pops:
        rows = slice(None) if len(pop.seeds) == 2 else slice(1, 2)
        pop.store(obs[rows], act[rows], reward[rows], next_obs[rows], done[rows])
        pop.learn()


def _check_state_round_trip(population: Any, build: Any, obs_dim: int, fail: Any) -> None:
    """``state_dict`` survives a safe torch file and the restored population continues
    exactly as the original does."""
    from navbench.checkpoint_io import load_checkpoint, save_checkpoint

    with tempfile.TemporaryDirectory() as folder:  # the way a trainer checkpoint holds it
        try:
            state = load_checkpoint(
                save_checkpoint(Path(folder) / "state.pt", population.state_dict())
            )
        except Exception as error:
            raise fail(f"state_dict() is not a plain, safe torch state ({error})") from None
    restored = build(list(population.seeds))
    restored.load_state_dict(state)
    generator = torch.Generator().manual_seed(9)
    for _ in range(2):  # acting, then learning from the same transitions
        obs = torch.rand((2, CHECK_ROBOTS, obs_dim), generator=generator)
        acts = [population.act(obs, explore=True), restored.act(obs, explore=True)]
        if not torch.equal(*acts):
            raise fail("a population restored from its state_dict() acts differently")
        _store_and_learn([population], obs, acts[0], torch.Generator().manual_seed(3))
        _store_and_learn([restored], obs, acts[1], torch.Generator().manual_seed(3))
    pairs = zip(population.actor_weights(0), restored.actor_weights(0), strict=True)
    if not all(torch.equal(a, b) for a, b in pairs):
        raise fail("a population restored from its state_dict() learns differently")
