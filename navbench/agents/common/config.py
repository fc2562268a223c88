"""The hyperparameters every off-policy learner shares, as a validated pydantic model.

An algorithm's config is a frozen pydantic model: each field typed, bounded and described, so
``navbench spec schema`` lists it and a bad value gets one line naming the field. Off-policy
learners (TD3, DDPG, SAC and plugins) extend :class:`OffPolicyConfig`, whose defaults are what
the paper states: actor lr 1e-4, critic lr 2e-4, gamma 0.99, batch 32, a 100 000-transition
pool, learning once it is full, 2 x 128 ReLU layers; tau 0.005 is the usual value (TD3 paper,
SB3).

Replay noise (the paper's idea, DL-*) is ``replay_noise_std``: the std of the Gaussian noise
added to s and s' of every transition as it is stored (observation units; 0 = plain replay).
``replay_noise_target`` says which components it touches (``all``, the paper's literal reading
and the default; ``rays``, the range readings only, as test-time sensor noise; or a list of
observation indices) and ``replay_noise_clipped`` whether perturbed components are clipped to the
range they take at test time (rays [0, 1]). They are options of the replay buffer, so every
off-policy learner has them.

Fields listed in a config's ``shared_fields`` fix array shapes or the update schedule and must
be equal across the agents of one population; the others may differ per agent.
"""

from __future__ import annotations

from typing import Annotated, Any, ClassVar

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

#: DL-* variants' default replay noise std (observation units; navbench's choice: the paper
#: states no value).
DEFAULT_REPLAY_NOISE_STD = 0.05
#: What replay noise may perturb by name: every component, or the range readings only.
NOISE_TARGETS = ("all", "rays")


class LearnerConfig(BaseModel):
    """Base of every learning algorithm's hyperparameters (frozen, unknown keys refused)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    #: Fields that must agree across a population's agents.
    shared_fields: ClassVar[tuple[str, ...]] = ()

    def to_dict(self) -> dict[str, Any]:
        """The hyperparameters as plain values (tuples stay tuples)."""
        return self.model_dump()

    def with_(self, **changes: Any) -> Any:
        """A validated copy with ``changes`` applied (same class)."""
        return type(self).model_validate({**self.model_dump(), **changes})

    @classmethod
    def per_agent_fields(cls) -> tuple[str, ...]:
        """The fields that may differ per agent (every field not in ``shared_fields``)."""
        return tuple(name for name in cls.model_fields if name not in cls.shared_fields)

    @classmethod
    def per_agent_numbers(cls) -> tuple[str, ...]:
        """The per-agent fields that are numbers (one tensor each over a population; what
        replay noise perturbs, for one, is not)."""
        fields = cls.model_fields
        return tuple(n for n in cls.per_agent_fields() if fields[n].annotation in (float, int))


class OffPolicyConfig(LearnerConfig):
    """Hyperparameters of an off-policy actor-critic learner with a replay buffer.

    Attributes:
        actor_lr, critic_lr: Adam learning rates.
        gamma: discount factor.
        tau: soft target-update rate (target <- (1 - tau) target + tau online).
        batch_size: transitions per gradient update (*shared*).
        buffer_size: replay capacity in transitions (*shared*).
        learning_starts: transitions stored before the first update (*shared*); until then the
            agent acts uniformly at random.
        replay_noise_std: std of the Gaussian noise added to s and s' when a transition is
            stored (DL-* variants; 0 = plain replay).
        replay_noise_target: what it perturbs: ``all`` components, the ``rays`` only, or a
            tuple of observation indices.
        replay_noise_clipped: whether perturbed components are clipped to their test-time range.
        hidden: widths of the hidden layers of actor and critics (*shared*).
        updates_per_step: gradient updates per vector-env step (*shared*).
    """

    shared_fields: ClassVar[tuple[str, ...]] = (
        "batch_size",
        "buffer_size",
        "learning_starts",
        "hidden",
        "updates_per_step",
    )

    actor_lr: Annotated[float, Field(gt=0, le=1, description="actor Adam learning rate")] = 1e-4
    critic_lr: Annotated[float, Field(gt=0, le=1, description="critic Adam learning rate")] = 2e-4
    gamma: Annotated[float, Field(ge=0, le=1, description="discount factor")] = 0.99
    tau: Annotated[float, Field(gt=0, le=1, description="soft target-update rate")] = 0.005
    batch_size: Annotated[int, Field(ge=1, description="minibatch size (transitions)")] = 32
    buffer_size: Annotated[int, Field(ge=1, description="replay capacity (transitions)")] = 100_000
    learning_starts: Annotated[
        int, Field(ge=0, description="transitions stored before learning starts")
    ] = 100_000
    replay_noise_std: Annotated[
        float,
        Field(ge=0, description="std of the Gaussian noise added to s and s' as stored (DL-*)"),
    ] = 0.0
    replay_noise_target: Annotated[
        str | tuple[int, ...],
        Field(
            description="what replay noise perturbs: all (every component of s and s'), rays "
            "(the range readings only) or a list of observation indices"
        ),
    ] = "all"
    replay_noise_clipped: Annotated[
        bool,
        Field(
            description="clip perturbed components to the range they take at test time "
            "(rays, goal range and speed [0, 1], bearing [-1, 1])"
        ),
    ] = False
    hidden: Annotated[
        tuple[int, ...], Field(min_length=1, description="hidden layer widths (actor, critics)")
    ] = (128, 128)
    updates_per_step: Annotated[
        int, Field(ge=1, description="gradient updates per vector-env step")
    ] = 1

    @field_validator("hidden")
    @classmethod
    def _positive_widths(cls, hidden: tuple[int, ...]) -> tuple[int, ...]:
        if any(h < 1 for h in hidden):
            raise ValueError(f"must be positive layer widths, got {list(hidden)}")
        return hidden

    @field_validator("replay_noise_target")
    @classmethod
    def _known_target(cls, target: str | tuple[int, ...]) -> str | tuple[int, ...]:
        if isinstance(target, str):
            if target not in NOISE_TARGETS:
                raise ValueError(
                    f"must be all, rays or a list of observation indices, got {target!r}"
                )
            return target
        if not target or min(target) < 0 or len(set(target)) != len(target):
            raise ValueError(
                f"must be a non-empty list of distinct observation indices (0 and up), got "
                f"{list(target)}"
            )
        return tuple(sorted(target))

    @model_validator(mode="after")
    def _learning_can_start(self) -> OffPolicyConfig:
        if self.learning_starts > self.buffer_size:
            raise ValueError(
                f"learning_starts: {self.learning_starts} exceeds buffer_size "
                f"{self.buffer_size}; learning could never start"
            )
        return self


def shared_config(configs: Any) -> Any:
    """The first of ``configs`` after checking that their shared fields agree; raises
    ``ValueError`` naming the first field that differs."""
    configs = list(configs)
    first = configs[0]
    for name in first.shared_fields:
        values = {repr(getattr(c, name)) for c in configs}
        if len(values) > 1:
            raise ValueError(
                f"{name}: must be the same for every agent of a population, got {sorted(values)}"
            )
    return first


def per_agent_tensor(configs: Any, name: str) -> Any:
    """The float tensor ``(K,)`` of field ``name`` over the agents' configs."""
    import torch

    return torch.tensor([float(getattr(c, name)) for c in configs])
