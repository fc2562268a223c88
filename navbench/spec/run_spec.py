"""RunSpec (the five sections together) and its JSON schema."""

from __future__ import annotations

import json
from typing import Any

import yaml
from pydantic import Field

from navbench.spec.algo import AlgoSection
from navbench.spec.sections import (
    EnvSection,
    EvalSection,
    Section,
    TrackingSection,
    TrainSection,
)

#: The spec fields (section.field) that say where, how fast and how safely a run runs, not
#: what it computes: two runs that differ only in these are the same configuration (a
#: checkpoint's cadence decides how much a stop loses, not what is learned).
RUNTIME_FIELDS = (
    "train.threads",
    "train.device",
    "train.checkpoint_every",
    "tracking.out",
    "tracking.tracking_uri",
)


class RunSpec(Section):
    """A complete training run: env, algorithm, training, evaluation and tracking."""

    env: EnvSection = Field(default_factory=EnvSection)
    algo: AlgoSection = Field(default_factory=AlgoSection)
    train: TrainSection = Field(default_factory=TrainSection)
    eval: EvalSection = Field(default_factory=EvalSection)
    tracking: TrackingSection = Field(default_factory=TrackingSection)

    def to_yaml(self) -> str:
        """The resolved spec as YAML (loadable by :func:`load_spec`), a password in the
        tracking URI masked (:mod:`navbench.redaction`)."""
        return yaml.safe_dump(self._recorded(), sort_keys=False)

    def _recorded(self) -> dict[str, Any]:
        """The spec as plain values, as navbench records it: credentials masked."""
        from navbench.redaction import mask_uri

        data = self.model_dump(mode="json")
        data["tracking"]["tracking_uri"] = mask_uri(data["tracking"].get("tracking_uri"))
        return data

    def with_tracking(self, **fields: Any) -> RunSpec:
        """This spec with those fields of its ``tracking`` section replaced (not validated
        again, as ``model_copy``)."""
        return self.model_copy(update={"tracking": self.tracking.model_copy(update=fields)})

    def flat(self) -> dict[str, str]:
        """``{"section.field": value}`` strings (MLflow params; credentials masked)."""
        out: dict[str, str] = {}

        def walk(prefix: str, value: Any) -> None:
            if isinstance(value, dict):
                for key, item in value.items():
                    walk(f"{prefix}.{key}" if prefix else key, item)
            else:
                out[prefix] = json.dumps(value) if isinstance(value, (list, dict)) else str(value)

        walk("", self._recorded())
        return out


def spec_json_schema() -> dict[str, Any]:
    """The JSON schema of a run spec, with ``algo`` as one alternative per registered
    algorithm (``name`` fixed, its config's own fields with the values it starts from;
    ``noise_std`` for replay noise; a field the algorithm fixes admits only its value)."""
    from navbench.agents import ALGOS
    from navbench.agents.registry import spec_key

    schema = RunSpec.model_json_schema()
    defs = schema.setdefault("$defs", {})
    common = AlgoSection.model_json_schema()["properties"]
    default_name = AlgoSection.model_fields["name"].default
    choices = []
    for entry in ALGOS:
        props: dict[str, Any] = {
            "name": {"const": entry.name, "description": entry.description},
            "preset": common["preset"],
        }
        algo = entry.value
        if algo.config is not None:
            config_schema = algo.config.model_json_schema()
            defs.update(config_schema.pop("$defs", {}))
            start = algo.make_config().model_dump(mode="json")
            for field, field_schema in config_schema["properties"].items():
                key = spec_key(field)
                if field in algo.fixed:  # only its own value (or null) is accepted
                    value = algo.fixed[field]
                    field_schema = {"description": f"fixed at {value!r} by {entry.name}"}
                    field_schema["const"] = value
                props[key] = _nullable(field_schema, start[field])
        choice = {
            "title": entry.name,
            "description": entry.description,
            "type": "object",
            "properties": props,
            "additionalProperties": False,
        }
        if entry.name != default_name:  # a section without a name is the default algorithm
            choice["required"] = ["name"]
        choices.append(choice)
    defs["AlgoSection"] = {
        "title": "AlgoSection",
        "description": AlgoSection.__doc__,
        "oneOf": choices,
    }
    return schema


def _nullable(field_schema: dict[str, Any], default: Any) -> dict[str, Any]:
    """A config field's schema that also admits null (the spec's "take the preset's value"),
    with the value the algorithm starts from as its default."""
    notes = {k: field_schema[k] for k in ("title", "description") if k in field_schema}
    core = {k: v for k, v in field_schema.items() if k not in ("title", "description", "default")}
    options = core.get("anyOf", [core])
    if {"type": "null"} not in options:
        options = [*options, {"type": "null"}]
    return {**notes, "anyOf": options, "default": default}
