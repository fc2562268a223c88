"""A simulator core's complete state as plain values, and back: what ``state_dict`` and
``load_state_dict`` of :class:`~navbench.envs.indoor.IndoorNavCore` (and every world built on
it) save and restore, so a restored core continues with exactly the same numbers."""

from __future__ import annotations

from typing import Any

import numpy as np

from navbench.envs.noise_streams import generators_from_states

#: The per-robot arrays of a core that its state holds.
ARRAYS = (
    "position",
    "heading",
    "speed",
    "goal",
    "start",
    "steps",
    "distance",
    "clearance",
    "readings",
    "executed_action",
    "action_replaced",
    "is_success",
    "collision",
    "obs",
    "seeds",
    "_seeded",
)


def core_state(core: Any) -> dict[str, Any]:
    """``core``'s state: its arrays, reward terms, layouts, its static world's part
    (``core._world_state()``), every robot's generator states and the pending noise draws."""
    return {
        "arrays": {name: getattr(core, name).copy() for name in ARRAYS},
        "reward_terms": {k: v.copy() for k, v in core.reward_terms.items()},
        "occupied": core.obstacles.occupied.copy(),
        "explicit": {r: c.copy() for r, c in core.obstacles.explicit.items()},
        **core._world_state(),
        "scenario_rngs": [g.bit_generator.state for g in core.scenario_rngs],
        "noise_rngs": [g.bit_generator.state for g in core.noise_rngs],
        "draws": {
            name: (d.buffer.copy(), d.cursor.copy())
            for name, d in (("fault", core._fault_draws), ("sensor", core._sensor_draws))
        },
    }


def restore_core_state(core: Any, state: dict[str, Any]) -> None:
    """Put what :func:`core_state` returned back into ``core`` (same number of robots and
    config); ``ValueError`` when it was saved for another number of robots."""
    arrays = state["arrays"]
    if arrays["position"].shape != core.position.shape:
        raise ValueError(
            f"state: saved for {len(arrays['position'])} robots, this env has {core.num_robots}"
        )
    for name in ARRAYS:
        getattr(core, name)[...] = arrays[name]
    for k, v in state["reward_terms"].items():
        core.reward_terms[k][...] = v
    core.obstacles.occupied[...] = state["occupied"]
    core.obstacles.explicit = {int(r): np.asarray(c) for r, c in state["explicit"].items()}
    core._load_world_state(state)
    core.scenario_rngs = generators_from_states(state["scenario_rngs"])
    core.noise_rngs = generators_from_states(state["noise_rngs"])
    for name, draws in (("fault", core._fault_draws), ("sensor", core._sensor_draws)):
        buffer, cursor = state["draws"][name]
        draws.buffer[...] = buffer
        draws.cursor[...] = cursor
