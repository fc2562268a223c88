"""Keeping some agents of a population: the rows of its state that belong to them.

A population whose agents finish at different times hands the survivors to a smaller
population (``retain``), built from their configs and seeds and loaded with their rows of the
state; each survivor then continues with exactly the numbers it would have had.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from torch import Tensor


def member_rows(agents: Sequence[int], population_size: int, copies: int = 1) -> list[int]:
    """Rows of ``agents`` in a stack of ``copies`` networks per agent (copy ``j`` of agent
    ``k`` of a population of ``population_size`` is row ``j * population_size + k``)."""
    return [j * population_size + k for j in range(copies) for k in agents]


def select_tensors(tensors: Sequence[Tensor], rows: Sequence[int]) -> list[Tensor]:
    """Copies of the ``rows`` (first axis) of each tensor."""
    return [t[list(rows)].clone() for t in tensors]


def select_adam(state: dict[str, Any], rows: Sequence[int]) -> dict[str, Any]:
    """A :class:`~navbench.agents.common.adam.StackedAdam` state restricted to ``rows``."""
    return {
        "step_count": state["step_count"],
        "lr": state["lr"][list(rows)].clone(),
        "exp_avg": select_tensors(state["exp_avg"], rows),
        "exp_avg_sq": select_tensors(state["exp_avg_sq"], rows),
    }


def select_replay(state: dict[str, Any], agents: Sequence[int]) -> dict[str, Any]:
    """A :class:`~navbench.agents.common.replay.PopulationReplay` state restricted to
    ``agents`` (they share the write position)."""
    rows = list(agents)
    return {
        key: value[rows].clone() if isinstance(value, Tensor) else value
        for key, value in state.items()
    }


def select_streams(groups: Sequence[Sequence[Any]], agents: Sequence[int]) -> list[list[Any]]:
    """Per-agent generator states (groups of one per agent) restricted to ``agents``."""
    return [[group[k] for k in agents] for group in groups]
