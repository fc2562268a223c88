"""What the trainer, checkpoints, policies and evaluation need from a learning algorithm.

A learning algorithm is a :class:`Population`: K independent agents of one algorithm trained
side by side (one per seed or per configuration), each driving M robots. Shapes: observations
``(K, M, obs_dim)``, actions ``(K, M, act_dim)`` in [-1, 1], rewards and done flags ``(K, M)``;
all float32 CPU tensors. Agent ``k`` must behave exactly as a lone agent with the same seed
and config would (every random draw from streams derived from its own seed).

An agent's deterministic policy is an :class:`ActorArchitecture` plus its weights
``[W0, b0, W1, b1, ...]`` (``W`` of shape ``(in, out)``): that is all a policy file holds, so
:class:`~navbench.agents.policy.Policy` runs any registered actor without the trainer's code.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any, ClassVar, Literal, Protocol, runtime_checkable

from torch import Tensor


@dataclass(frozen=True)
class ActorArchitecture:
    """How to run a deterministic actor from its weights.

    Attributes:
        sizes: layer widths, input first (``obs_dim, *hidden, out``).
        activation: between hidden layers: ``"relu"`` or ``"tanh"``.
        head: ``"deterministic"`` (the last layer is the action before squashing) or
            ``"gaussian"`` (the last layer is ``[mean, log_std]``; the policy acts on the mean).
        squash: ``"tanh"`` (actions in (-1, 1)) or ``"clip"`` (clipped to [-1, 1]).
    """

    sizes: tuple[int, ...]
    activation: Literal["relu", "tanh"] = "relu"
    head: Literal["deterministic", "gaussian"] = "deterministic"
    squash: Literal["tanh", "clip"] = "tanh"

    @property
    def obs_dim(self) -> int:
        """Observation size."""
        return self.sizes[0]

    @property
    def act_dim(self) -> int:
        """Action size (half the output of a gaussian head)."""
        return self.sizes[-1] // 2 if self.head == "gaussian" else self.sizes[-1]

    def to_dict(self) -> dict[str, Any]:
        """Plain values for a policy file (``kind`` names the family: an MLP)."""
        return {"kind": "mlp", **asdict(self), "sizes": list(self.sizes)}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> ActorArchitecture:
        """The architecture a policy file recorded; ``ValueError`` for an unknown one."""
        if data.get("kind") != "mlp":
            raise ValueError(f"policy architecture: unknown kind {data.get('kind')!r}")
        arch = cls(
            tuple(int(s) for s in data["sizes"]),
            data.get("activation", "relu"),
            data.get("head", "deterministic"),
            data.get("squash", "tanh"),
        )
        if arch.activation not in ("relu", "tanh") or arch.head not in (
            "deterministic",
            "gaussian",
        ):
            raise ValueError(f"policy architecture: unsupported {data}")
        if arch.squash not in ("tanh", "clip"):
            raise ValueError(f"policy architecture: unsupported squash {arch.squash!r}")
        return arch


@runtime_checkable
class Population(Protocol):
    """K agents of one learning algorithm (see the module docstring for shapes and units).

    Constructed as ``cls(configs, seeds, obs_dim, act_dim)``: one config (an instance of
    ``config_class``) and one integer seed per agent.
    """

    #: The pydantic model of one agent's hyperparameters.
    config_class: ClassVar[type[Any]]
    configs: list[Any]
    seeds: list[int]

    def act(self, obs: Tensor, explore: bool) -> Tensor:
        """Actions for ``obs``: with exploration when ``explore`` (uniformly random before
        learning starts), else each agent's deterministic policy."""
        ...

    def store(
        self, obs: Tensor, action: Tensor, reward: Tensor, next_obs: Tensor, terminated: Tensor
    ) -> None:
        """Store one step's M transitions per agent (``terminated``: 1 where s' is terminal,
        0 for a time-limit truncation, which bootstraps)."""
        ...

    def ready(self) -> bool:
        """Whether learning has started (enough transitions stored)."""
        ...

    def learn(self) -> Mapping[str, Tensor] | None:
        """This step's gradient updates, if learning has started; per-agent diagnostics
        ``(K,)`` of the last one, by name (a ``dict``, or any mapping; None before learning
        starts)."""
        ...

    @property
    def architecture(self) -> ActorArchitecture:
        """The architecture of every agent's deterministic actor."""
        ...

    def actor_weights(self, agent: int) -> list[Tensor]:
        """Copies of agent ``agent``'s actor weights ``[W0, b0, ...]`` (see the module
        docstring)."""
        ...

    def state_dict(self) -> dict[str, Any]:
        """Everything needed to continue exactly (tensors, numbers, lists and dicts only)."""
        ...

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore what :meth:`state_dict` returned."""
        ...


def check_population_args(configs: Sequence[Any], seeds: Sequence[int]) -> None:
    """Raise ``ValueError`` unless there is one seed per config and at least one agent."""
    if len(configs) != len(seeds) or not configs:
        raise ValueError("seeds: need one seed per agent configuration")
