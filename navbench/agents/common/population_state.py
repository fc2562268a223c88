"""A population's complete state, written once for every learner: which networks, tensors and
optimisers it holds and which generator groups it draws from (a :class:`StateLayout`), and the
three things made from that: its ``state_dict``, restoring one, and the state of a subset of
its agents (``retain``).

The state (what checkpoints hold) is a dict of plain values: each network's parameters as a
list of tensors, each tensor, each :class:`~navbench.agents.common.adam.StackedAdam`'s state,
``replay`` (:class:`~navbench.agents.common.replay.PopulationReplay`'s), ``generators`` (one
format: ``{group name: [per-agent generator states]}``) and ``updates``. navbench 0.2's SAC
wrote its generator groups as a list; :func:`load_population_state` reads that too.

A population that uses it has the attributes the layout names, ``replay``, ``updates`` and a
``_streams()`` method returning its generator groups in the layout's order.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import torch

from navbench.agents.common.seeding import generator_states, restore_generators
from navbench.agents.common.selection import (
    select_adam,
    select_replay,
    select_streams,
    select_tensors,
)

#: Whose rows a stacked piece of state has: one per agent, or one per agent and critic.
Rows = Literal["agents", "critics"]


@dataclass(frozen=True)
class StateLayout:
    """What a population's state holds, by attribute name, with the rows each is stacked by.

    Attributes:
        networks: :class:`~navbench.agents.common.networks.StackedMLP` attributes.
        streams: the names of the generator groups ``_streams()`` returns, in its order.
        optimisers: :class:`~navbench.agents.common.adam.StackedAdam` attributes.
        tensors: plain tensor attributes (SAC's ``log_alpha``), first axis the rows.
    """

    networks: Mapping[str, Rows]
    streams: tuple[str, ...]
    optimisers: Mapping[str, Rows] = field(default_factory=dict)
    tensors: Mapping[str, Rows] = field(default_factory=dict)


def population_state(population: Any, layout: StateLayout) -> dict[str, Any]:
    """Everything needed to continue exactly (tensors, numbers, lists and dicts only)."""
    state: dict[str, Any] = {
        name: [p.detach().clone() for p in getattr(population, name).parameters()]
        for name in layout.networks
    }
    state |= {name: getattr(population, name).detach().clone() for name in layout.tensors}
    state |= {name: getattr(population, name).state_dict() for name in layout.optimisers}
    groups = generator_states(population._streams())
    state["replay"] = population.replay.state_dict()
    state["generators"] = dict(zip(layout.streams, groups, strict=True))
    state["updates"] = population.updates
    return state


@torch.no_grad()
def load_population_state(population: Any, layout: StateLayout, state: dict[str, Any]) -> None:
    """Restore what :func:`population_state` returned (or navbench 0.2 wrote)."""
    for name in layout.networks:
        for dst, src in zip(getattr(population, name).parameters(), state[name], strict=True):
            dst.copy_(src)
    for name in layout.tensors:
        getattr(population, name).copy_(state[name])
    for name in layout.optimisers:
        getattr(population, name).load_state_dict(state[name])
    population.replay.load_state_dict(state["replay"])
    restore_generators(population._streams(), generator_groups(layout, state["generators"]))
    population.updates = int(state["updates"])


def generator_groups(layout: StateLayout, saved: Any) -> list[Any]:
    """The saved generator groups in the layout's order: from ``{name: states}``, or from the
    list navbench 0.2's SAC wrote (already in that order)."""
    if isinstance(saved, Mapping):
        return [saved[name] for name in layout.streams]
    return list(saved)


def retained_state(
    state: dict[str, Any], layout: StateLayout, keep: Sequence[int], critics: Sequence[int]
) -> dict[str, Any]:
    """The state of only the agents ``keep`` (indices), ``critics`` being their critics' rows
    (:func:`~navbench.agents.common.selection.member_rows`), for a population of them."""
    rows = {"agents": list(keep), "critics": list(critics)}
    out: dict[str, Any] = {
        name: select_tensors(state[name], rows[kind]) for name, kind in layout.networks.items()
    }
    out |= {name: state[name][rows[kind]].clone() for name, kind in layout.tensors.items()}
    out |= {name: select_adam(state[name], rows[kind]) for name, kind in layout.optimisers.items()}
    streams = select_streams(generator_groups(layout, state["generators"]), list(keep))
    out["replay"] = select_replay(state["replay"], list(keep))
    out["generators"] = dict(zip(layout.streams, streams, strict=True))
    out["updates"] = state["updates"]
    return out
