"""What navbench needs from a learning algorithm beyond its method names, and a check of it:
the counterpart of :mod:`navbench.envs.contract` for :class:`~navbench.agents.interface.Population`.

:func:`check_population` builds the algorithm's population on random observations (no env, no
tracking) and checks, before a training starts, what would otherwise fail only later:

- each agent's ``actor_weights`` have the layout its ``architecture`` says (``W`` of shape
  ``(in, out)``, ``b`` of ``out`` values) and, run as a policy file runs them, act as the
  population's own deterministic actions do;
- agent ``k`` of a population acts as a lone agent with the same seed and config does, step
  after step (every random draw from its own seed's streams);
- ``state_dict`` holds only what a safe torch file can (tensors, numbers, strings, lists,
  dicts), and a population restored from it continues exactly as the original.
"""

from __future__ import annotations

import io
from typing import Any

import torch

#: Steps of random transitions the check plays (acting, storing, learning).
CHECK_STEPS = 4
#: Robots per agent in the check.
CHECK_ROBOTS = 3


class PopulationContractError(ValueError):
    """A learning algorithm's population does not do what navbench needs; one line says what."""


def check_population(name: str, config: Any, obs_dim: int, act_dim: int) -> None:
    """Raise :class:`PopulationContractError` (one line naming the first fault) unless the
    registered algorithm ``name``, with ``config`` for every agent, meets the contract above."""
    from navbench.agents import ALGOS

    spec = ALGOS.get(name)

    def build(seeds: list[int]) -> Any:
        return spec.build_population([config] * len(seeds), seeds, obs_dim, act_dim)

    def fail(what: str) -> PopulationContractError:
        return PopulationContractError(
            f"algo.name: {name}'s population does not meet navbench's population contract "
            f"(docs/algorithms.md): {what}"
        )

    pair, lone = build([11, 23]), build([23])
    _check_weights(pair, obs_dim, fail)
    generator = torch.Generator().manual_seed(0)
    for step in range(CHECK_STEPS):
        obs = torch.rand((2, CHECK_ROBOTS, obs_dim), generator=generator)
        both, alone = pair.act(obs, explore=True), lone.act(obs[1:], explore=True)
        if not torch.equal(both[1:], alone):
            raise fail(f"agent 1 acts differently from a lone agent with its seed (step {step})")
        _store_and_learn([pair, lone], obs, both, generator)
    _check_state_round_trip(pair, build, obs_dim, fail)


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
    buffer = io.BytesIO()
    try:
        torch.save(population.state_dict(), buffer)
        buffer.seek(0)
        state = torch.load(buffer, weights_only=True)
    except Exception as error:
        raise fail(f"state_dict() is not a plain, safe torch state ({error})") from None
    restored = build(list(population.seeds))
    restored.load_state_dict(state)
    obs = torch.rand((2, CHECK_ROBOTS, obs_dim), generator=torch.Generator().manual_seed(9))
    if not torch.equal(population.act(obs, explore=True), restored.act(obs, explore=True)):
        raise fail("a population restored from its state_dict() acts differently")
