"""The ``algo`` section: a registered algorithm and its hyperparameters, validated by that
algorithm's own config class."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import ConfigDict, Field, ValidationError, field_validator, model_validator

from navbench.spec.keys import unknown_key
from navbench.spec.sections import Section


def evaluate_baseline_hint(name: str) -> str:
    """How to evaluate baseline ``name``, for the errors that refuse to train one."""
    return f"evaluate it with: navbench evaluate --algo {name}"


class AlgoSection(Section):
    """The algorithm and its hyperparameters. ``name`` picks a registered algorithm whose own
    config validates every other key (``navbench spec schema`` lists each algorithm's); a key
    left out or set to null takes the preset's value."""

    model_config = ConfigDict(extra="allow", validate_assignment=True)

    name: Annotated[str, Field(description="registered algorithm (navbench list algos)")] = (
        "dl-ddpg"
    )
    preset: Annotated[Literal["paper"], Field(description="base hyperparameters")] = "paper"
    noise_std: Annotated[
        float | None,
        Field(
            ge=0,
            description="replay noise: std of the Gaussian noise added to s and s' as they are "
            "stored (any off-policy learner; DL-* default 0.05)",
        ),
    ] = None

    @field_validator("name")
    @classmethod
    def _known_algo(cls, name: str) -> str:
        from navbench.agents import ALGOS

        try:
            ALGOS.entry(name)  # a module:attr name imports its module
        except KeyError as error:
            raise ValueError(error.args[0]) from None
        return name

    def overrides(self) -> dict[str, Any]:
        """The hyperparameters set in the spec (non-null keys), as config fields (``noise_std``
        becomes ``replay_noise_std``)."""
        data = {k: v for k, v in (self.model_extra or {}).items() if v is not None}
        if self.noise_std is not None:
            data["replay_noise_std"] = self.noise_std
        return data

    @model_validator(mode="after")
    def _buildable(self) -> AlgoSection:
        from navbench.agents import ALGOS

        if ALGOS.get(self.name).learning:
            self.agent_config()
        elif self.overrides():
            raise ValueError(
                f"{self.name} is a baseline: it takes no hyperparameters and does not train; "
                + evaluate_baseline_hint(self.name)
            )
        return self

    def agent_config(self) -> Any:
        """The resolved config of a learning algorithm (an instance of its config class);
        ``ValueError`` naming the field and the algorithm otherwise."""
        from navbench.agents import ALGOS
        from navbench.agents.registry import NOISE_FIELD, NOISE_KEY

        algo = ALGOS.get(self.name)
        if algo.config is None:
            raise ValueError(f"{self.name} does not learn")
        fields = algo.config.model_fields
        if self.noise_std is not None and (self.model_extra or {}).get(NOISE_FIELD) is not None:
            raise ValueError(f"{NOISE_KEY}: set replay noise once, as {NOISE_KEY} only")
        overrides = self.overrides()
        keys = [NOISE_KEY if f == NOISE_FIELD else f for f in fields]  # fixed ones too
        for key in overrides:
            if key == NOISE_FIELD and key not in fields:
                raise ValueError(f"{NOISE_KEY}: {self.name} has no replay to add noise to")
            if key not in fields:
                raise ValueError(f"{key}: {unknown_key(key, keys, self.name)}")
        try:
            return algo.make_config(**overrides)
        except ValidationError as error:
            item = error.errors()[0]
            where = ".".join(str(p) for p in item["loc"])
            message = item["msg"].removeprefix("Value error, ")
            raise ValueError(f"{where + ': ' if where else ''}{message} ({self.name})") from None
        except ValueError as error:
            raise ValueError(f"{error} ({self.name})") from None

    def variant(self) -> str:
        """What runs of this section are called, e.g. ``dl-td3`` for ``td3`` with replay noise
        (see :func:`~navbench.agents.registry.variant_label`)."""
        from navbench.agents import ALGOS, variant_label

        if not ALGOS.get(self.name).learning:
            return self.name
        return variant_label(self.name, self.agent_config())
