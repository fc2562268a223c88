"""Every file format navbench writes for agents: trainer checkpoints and policy files.

Both are ``torch.save`` of plain containers, tensors and numbers, written atomically and read
back with ``torch.load(weights_only=True)`` -- loading never unpickles code. numpy arrays are
stored as tensors tagged ``{"__numpy__": tensor}`` and come back as arrays.

Formats (the ``format`` key):

- ``navbench-policy/2``: ``algo``, ``metadata``, ``architecture`` (actor kind, layer sizes,
  activation, head, squashing: :class:`~navbench.agents.interface.ActorArchitecture`) and
  ``weights`` ``[W0, b0, ...]``. ``navbench-policy/1`` (no architecture) is a ReLU MLP with a
  tanh output, as every policy of navbench 0.1 (``examples/paper/policies/``) was.
- ``navbench-trainer/2``: the trainer's complete state (see
  :meth:`~navbench.training.trainer.PopulationTrainer.state_dict`), whose ``algo`` is a
  registered algorithm, ``configs`` that algorithm's config dicts, and ``policy`` every
  agent's current deterministic actor (architecture and weights), so a policy loads from a
  checkpoint without building the trainer. ``navbench-trainer/1`` was always a TD3-family
  population and had no ``policy``: :func:`upgrade_trainer_state` fills both in.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

import numpy as np
import torch

from navbench.atomic import atomic_write_bytes

_NUMPY = "__numpy__"


def _pack(obj: Any) -> Any:
    if isinstance(obj, np.ndarray):
        return {_NUMPY: torch.from_numpy(np.ascontiguousarray(obj).copy())}
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, dict):
        return {k: _pack(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        packed = [_pack(v) for v in obj]
        return packed if isinstance(obj, list) else tuple(packed)
    return obj


def _unpack(obj: Any) -> Any:
    if isinstance(obj, dict):
        if set(obj) == {_NUMPY}:
            return obj[_NUMPY].numpy()
        return {k: _unpack(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_unpack(v) for v in obj]
    if isinstance(obj, tuple):
        return tuple(_unpack(v) for v in obj)
    return obj


def save_checkpoint(path: str | Path, state: dict[str, Any]) -> Path:
    """Write ``state`` to ``path`` atomically (temp file + rename); returns the path."""
    buffer = io.BytesIO()
    torch.save(_pack(state), buffer)
    return atomic_write_bytes(path, buffer.getvalue())


def load_checkpoint(path: str | Path) -> dict[str, Any]:
    """Read a file written by :func:`save_checkpoint` (``weights_only=True``)."""
    try:
        state = torch.load(Path(path), map_location="cpu", weights_only=True)
    except FileNotFoundError:
        raise
    except Exception as error:
        # one line, never torch's advice to load with weights_only=False (that would run code)
        why = "it would run code to load" if "GLOBAL" in str(error) else "unreadable"
        raise ValueError(
            f"{path}: not a navbench policy or checkpoint ({why}); nothing in it was run"
        ) from None
    if not isinstance(state, dict):
        raise ValueError(f"{path}: not a navbench policy or checkpoint (no navbench format)")
    return _unpack(state)


# ------------------------------------------------------------------------------- formats
POLICY_FORMAT = "navbench-policy/2"
POLICY_FORMAT_1 = "navbench-policy/1"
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


def save_policy(path: str | Path, policy: Any) -> Path:
    """Write ``policy`` (a :class:`~navbench.agents.policy.Policy`) as a format-2 policy
    file, atomically; returns the path."""
    return save_checkpoint(
        path,
        {
            "format": POLICY_FORMAT,
            "algo": policy.algo,
            "metadata": policy.metadata,
            "architecture": policy.architecture.to_dict(),
            "weights": policy.weights,
        },
    )


def load_policy(path: str | Path, agent: int = 0) -> Any:
    """The deterministic :class:`~navbench.agents.policy.Policy` stored at ``path``: a policy
    file (format 1 or 2), or agent ``agent`` of a trainer checkpoint (its snapshot at the
    budget if it reached it). Raises ``ValueError`` for anything else."""
    from navbench.agents.interface import ActorArchitecture
    from navbench.agents.policy import Policy

    state = load_checkpoint(path)
    if state.get("format") == POLICY_FORMAT:
        arch = ActorArchitecture.from_dict(state["architecture"])
        return Policy(state["weights"], state["algo"], state["metadata"], arch)
    if state.get("format") == POLICY_FORMAT_1:
        return Policy(state["weights"], state["algo"], state["metadata"])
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
