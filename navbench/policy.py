"""Trained policies as small files, and ``navbench.load_policy``.

A policy file holds one agent's actor weights and what is needed to run it, nothing else; it
loads with ``torch.load(weights_only=True)``. ``load_policy`` also accepts a trainer checkpoint
(``agent=`` picks the agent).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import torch
from numpy.typing import NDArray

from navbench.checkpoint import load_checkpoint, save_checkpoint

POLICY_FORMAT = "navbench-policy/1"


class Policy:
    """A deterministic policy: observations ``(N, obs_dim)`` -> actions ``(N, act_dim)`` in
    [-1, 1] (float32 numpy), the trained actor without exploration noise.

    Attributes:
        algo: the algorithm that trained it; ``metadata``: seed, episodes and the like.
    """

    def __init__(self, weights: list[torch.Tensor], algo: str, metadata: dict[str, Any]) -> None:
        if len(weights) % 2 or not weights:
            raise ValueError("weights: expected [W0, b0, W1, b1, ...]")
        self.weights = [w.detach().to(torch.float32).clone() for w in weights]
        self.algo = algo
        self.metadata = dict(metadata)
        self.obs_dim = int(self.weights[0].shape[0])
        self.act_dim = int(self.weights[-1].shape[-1])

    @torch.no_grad()
    def __call__(self, obs: NDArray[Any]) -> NDArray[np.float32]:
        x = torch.as_tensor(np.asarray(obs, dtype=np.float32))
        if x.ndim != 2 or x.shape[1] != self.obs_dim:
            raise ValueError(f"obs: expected shape (N, {self.obs_dim}), got {tuple(x.shape)}")
        layers = len(self.weights) // 2
        for i in range(layers):
            x = torch.addmm(self.weights[2 * i + 1].reshape(1, -1), x, self.weights[2 * i])
            x = torch.relu(x) if i < layers - 1 else torch.tanh(x)
        return x.numpy()

    def save(self, path: str | Path) -> Path:
        """Write the policy file atomically; returns the path."""
        return save_checkpoint(
            path,
            {
                "format": POLICY_FORMAT,
                "algo": self.algo,
                "metadata": self.metadata,
                "weights": self.weights,
            },
        )


def load_policy(path: str | Path, agent: int = 0) -> Policy:
    """The deterministic policy stored at ``path``: a policy file, or agent ``agent`` of a
    trainer checkpoint. Raises ``ValueError`` for anything else."""
    state = load_checkpoint(path)
    if state.get("format") == POLICY_FORMAT:
        return Policy(state["weights"], state["algo"], state["metadata"])
    from navbench.train import CHECKPOINT_FORMAT

    if state.get("format") == CHECKPOINT_FORMAT:
        seeds = state["seeds"]
        if not 0 <= agent < len(seeds):
            raise ValueError(f"agent: the checkpoint holds agents 0..{len(seeds) - 1}, not {agent}")
        final = state["final_actor"]
        weights = (
            final[agent] if agent in final else [p[agent] for p in state["population"]["actor"]]
        )
        metadata = {"seed": seeds[agent], "agent": agent, "source": str(path)}
        return Policy(weights, state.get("algo", "unknown"), metadata)
    raise ValueError(f"{path}: neither a navbench policy nor a trainer checkpoint")
