"""Hyperparameters of the actor-critic agents, and the paper's preset.

What the paper states (actor lr 1e-4, critic lr 2e-4, gamma 0.99, batch 32, a 100 000-transition
pool, learning once it is full, 2 x 128 ReLU layers) is the ``paper`` preset; what it does not
(tau, exploration, TD3's smoothing and delay) takes the usual values of the TD3 paper and
Stable-Baselines3: tau 0.005, Gaussian exploration std 0.1, target smoothing 0.2 clipped at 0.5,
actor and target updates every 2 critic updates.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import asdict, dataclass, fields, replace
from typing import Any


@dataclass(frozen=True)
class AgentConfig:
    """One agent's hyperparameters. Fields marked *shared* must be equal across a population
    (they fix array shapes or the update schedule); the others may differ per agent.

    Attributes:
        actor_lr, critic_lr: Adam learning rates.
        gamma: discount factor.
        tau: soft target-update rate (target <- (1 - tau) target + tau online).
        batch_size: transitions per gradient update (*shared*).
        buffer_size: replay capacity in transitions (*shared*).
        learning_starts: transitions stored before the first update (*shared*); until then the
            agent acts uniformly at random.
        exploration_std: std of the Gaussian noise added to the actor's action while training.
        n_critics: 2 = TD3's twin critics with a min target, 1 = DDPG (*shared*).
        policy_noise, noise_clip: target-policy smoothing noise std and clip (0 = none).
        policy_delay: critic updates per actor and target update (*shared*).
        replay_noise_std: DL-DDPG's perturbation: std of the Gaussian noise added to s and s'
            when a transition is stored (0 = plain replay).
        hidden: widths of the hidden layers of actor and critics (*shared*).
        updates_per_step: gradient updates per vector-env step (*shared*).
    """

    actor_lr: float = 1e-4
    critic_lr: float = 2e-4
    gamma: float = 0.99
    tau: float = 0.005
    batch_size: int = 32
    buffer_size: int = 100_000
    learning_starts: int = 100_000
    exploration_std: float = 0.1
    n_critics: int = 2
    policy_noise: float = 0.2
    noise_clip: float = 0.5
    policy_delay: int = 2
    replay_noise_std: float = 0.0
    hidden: tuple[int, ...] = (128, 128)
    updates_per_step: int = 1

    def __post_init__(self) -> None:
        object.__setattr__(self, "hidden", tuple(self.hidden))
        for name in ("actor_lr", "critic_lr", "tau"):
            _check(name, getattr(self, name), "must be a number in (0, 1]", lambda v: 0 < v <= 1)
        _check("gamma", self.gamma, "must be a number in [0, 1]", lambda v: 0 <= v <= 1)
        for name in ("exploration_std", "policy_noise", "noise_clip", "replay_noise_std"):
            _check(name, getattr(self, name), "must be a number >= 0", lambda v: v >= 0)
        for name in ("batch_size", "buffer_size", "policy_delay", "updates_per_step"):
            _check_int(name, getattr(self, name), 1)
        _check_int("learning_starts", self.learning_starts, 0)
        if self.n_critics not in (1, 2):
            raise ValueError(f"n_critics: must be 1 (DDPG) or 2 (TD3), got {self.n_critics!r}")
        if not self.hidden or any(
            not isinstance(h, numbers.Integral) or isinstance(h, bool) or h < 1 for h in self.hidden
        ):
            raise ValueError(f"hidden: must be positive layer widths, got {self.hidden!r}")
        if self.learning_starts > self.buffer_size:
            raise ValueError(
                f"learning_starts: {self.learning_starts} exceeds buffer_size "
                f"{self.buffer_size}; learning could never start"
            )

    def to_dict(self) -> dict[str, Any]:
        """The hyperparameters as plain values."""
        return asdict(self)

    def with_(self, **changes: Any) -> AgentConfig:
        """A copy with ``changes`` applied (validated)."""
        return replace(self, **changes)


#: Fields that must be equal across the agents of one population.
SHARED_FIELDS = (
    "batch_size",
    "buffer_size",
    "learning_starts",
    "n_critics",
    "policy_delay",
    "hidden",
    "updates_per_step",
)
#: Fields that may differ per agent (become per-agent tensors).
PER_AGENT_FIELDS = tuple(f.name for f in fields(AgentConfig) if f.name not in SHARED_FIELDS)


def _check(name: str, value: Any, message: str, ok: Any) -> None:
    if (
        not isinstance(value, numbers.Real)
        or isinstance(value, bool)
        or not math.isfinite(value)
        or not ok(value)
    ):
        raise ValueError(f"{name}: {message}, got {value!r}")


def _check_int(name: str, value: Any, minimum: int) -> None:
    if not isinstance(value, numbers.Integral) or isinstance(value, bool) or value < minimum:
        raise ValueError(f"{name}: must be an integer >= {minimum}, got {value!r}")


#: The paper's stated hyperparameters with the usual values for the rest (TD3 defaults).
PAPER = AgentConfig()

#: TD3's defining settings: twin critics (the delay and smoothing defaults are PAPER's).
TD3_SETTINGS: dict[str, Any] = {"n_critics": 2}


def td3_config(base: AgentConfig = PAPER, **changes: Any) -> AgentConfig:
    """``base`` turned into a TD3 agent with ``changes`` (any field but ``n_critics``; no
    replay perturbation unless asked)."""
    return base.with_(**{"replay_noise_std": 0.0, **changes, **TD3_SETTINGS})
