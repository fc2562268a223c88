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
        becomes ``replay_noise_std``, ``noise_target`` ``replay_noise_target``, ``noise_clipped``
        ``replay_noise_clipped``)."""
        from navbench.agents.registry import config_field

        extra = (self.model_extra or {}).items()
        data = {config_field(k): v for k, v in extra if v is not None}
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
        from navbench.agents.registry import NOISE_KEY, NOISE_KEYS, spec_key

        algo = ALGOS.get(self.name)
        if algo.config is None:
            raise ValueError(f"{self.name} does not learn")
        fields = algo.config.model_fields
        extra = self.model_extra or {}
        for field, key in NOISE_KEYS.items():  # the config's own name, or the spec's: once
            given = self.noise_std if key == NOISE_KEY else extra.get(key)
            if given is not None and extra.get(field) is not None:
                raise ValueError(f"{key}: set replay noise once, as {key} only")
        overrides = self.overrides()
        keys = [spec_key(f) for f in fields]  # fixed ones too
        for field in overrides:
            if field in NOISE_KEYS and field not in fields:
                raise ValueError(f"{spec_key(field)}: {self.name} has no replay to add noise to")
            if field not in fields:
                raise ValueError(f"{field}: {unknown_key(field, keys, self.name)}")
        try:
            return algo.make_config(**overrides)
        except ValidationError as error:
            item = error.errors()[0]
            where = ".".join(spec_key(str(p)) for p in item["loc"])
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
