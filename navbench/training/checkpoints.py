"""Trainer checkpoints, and :func:`load_policy` for every file a policy comes from.

Both kinds of file are navbench's safe torch files (:mod:`navbench.checkpoint_io`: loading
never unpickles code); policy files are written beside the policy
(:mod:`navbench.agents.policy`, ``navbench-policy/2`` and ``/1``) and re-exported here as
navbench 0.2 had them.

Formats (the ``format`` key):

- ``navbench-trainer/2``: the trainer's complete state (see
  :meth:`~navbench.training.trainer.PopulationTrainer.state_dict`), whose ``algo`` is a
  registered algorithm, ``configs`` that algorithm's config dicts, and ``policy`` every
  agent's current deterministic actor (architecture and weights), so a policy loads from a
  checkpoint without building the trainer. ``navbench-trainer/1`` was always a TD3-family
  population and had no ``policy``: :func:`upgrade_trainer_state` fills both in.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch

from navbench.agents.policy import POLICY_FORMAT, POLICY_FORMAT_1, policy_from_state, save_policy
from navbench.checkpoint_io import load_checkpoint, save_checkpoint

__all__ = [
    "POLICY_FORMAT",
    "POLICY_FORMAT_1",
    "TRAINER_FORMAT",
    "TRAINER_FORMAT_1",
    "env_params_from_file",
    "is_trainer_state",
    "load_checkpoint",
    "load_policy",
    "on_cpu",
    "plain_params",
    "save_checkpoint",
    "save_policy",
    "upgrade_trainer_state",
]

# ------------------------------------------------------------------------------- formats
TRAINER_FORMAT = "navbench-trainer/2"
TRAINER_FORMAT_1 = "navbench-trainer/1"


def env_params_from_file(params: dict[str, Any]) -> dict[str, Any]:
    """Env parameters as a file stores them (lists) back to the tuples the env takes."""
    return {k: tuple(v) if isinstance(v, list) else v for k, v in params.items()}


def is_trainer_state(state: dict[str, Any]) -> bool:
    """Whether ``state`` is a trainer checkpoint (any format)."""
    return state.get("format") in (TRAINER_FORMAT, TRAINER_FORMAT_1)


def upgrade_trainer_state(state: dict[str, Any]) -> dict[str, Any]:
    """A trainer checkpoint's state in the current format; ``ValueError`` for other files.

    Format 1 held a TD3-family population under whatever ``algo`` label the trainer was given
    (``custom`` by default): an unregistered label becomes ``td3``, whose population reads the
    same state; the actor weights are lifted out of the population's state into ``policy``."""
    from navbench.agents import ALGOS

    if state.get("format") == TRAINER_FORMAT:
        return state
    if state.get("format") != TRAINER_FORMAT_1:
        raise ValueError("checkpoint: not a navbench trainer checkpoint")
    algo = state.get("algo", "td3")
    if algo not in ALGOS or ALGOS.get(algo).population != ALGOS.get("td3").population:
        algo = "td3"
    actor = state["population"]["actor"]
    sizes = [int(actor[0].shape[1]), *(int(w.shape[2]) for w in actor[::2])]
    agents = len(state["seeds"])
    policy = {
        "architecture": {"kind": "mlp", "sizes": sizes},
        "weights": [[p[k].clone() for p in actor] for k in range(agents)],
    }
    return {**state, "format": TRAINER_FORMAT, "algo": algo, "policy": policy}


def load_policy(path: str | Path, agent: int = 0) -> Any:
    """The deterministic :class:`~navbench.agents.policy.Policy` stored at ``path``: a policy
    file (format 1 or 2), or agent ``agent`` of a trainer checkpoint (its snapshot at the
    budget if it reached it). Raises ``ValueError`` for anything else."""
    from navbench.agents.interface import ActorArchitecture
    from navbench.agents.policy import Policy

    state = load_checkpoint(path)
    if state.get("format") in (POLICY_FORMAT, POLICY_FORMAT_1):
        return policy_from_state(state)
    if not is_trainer_state(state):
        raise ValueError(f"{path}: neither a navbench policy nor a trainer checkpoint")
    state = upgrade_trainer_state(state)
    seeds = state["seeds"]
    if not 0 <= agent < len(seeds):
        raise ValueError(f"agent: the checkpoint holds agents 0..{len(seeds) - 1}, not {agent}")
    final = state["final_actor"]
    weights = final[agent] if agent in final else state["policy"]["weights"][agent]
    arch = ActorArchitecture.from_dict(state["policy"]["architecture"])
    metadata = {"seed": seeds[agent], "agent": agent, "source": str(path)}
    # the world it was trained in (an export or a render of the checkpoint plays there)
    metadata["env"] = state.get("env_name", "IndoorNav-v0")
    metadata["env_params"] = state["env_params"]
    if state.get("launch_dir") is not None:
        metadata["launch_dir"] = state["launch_dir"]
    return Policy(weights, state["algo"], metadata, arch)


def on_cpu(value: Any) -> Any:
    """``value`` with every tensor in it (nested dicts and lists) moved to the CPU."""
    if isinstance(value, torch.Tensor):
        return value.cpu()
    if isinstance(value, dict):
        return {k: on_cpu(v) for k, v in value.items()}
    if isinstance(value, list):
        return [on_cpu(v) for v in value]
    return value


def plain_params(params: dict[str, Any]) -> dict[str, Any]:
    """Env parameters as checkpoint-safe values (tuples become lists)."""
    return {
        k: list(v) if isinstance(v, tuple) else (dict(v) if isinstance(v, dict) else v)
        for k, v in params.items()
    }
