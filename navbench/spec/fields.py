"""The fields of a run spec as rows to read: key, type (with its bounds), default and meaning,
made from the sections' pydantic fields and the chosen algorithm's config (``navbench spec
schema --fields``)."""

from __future__ import annotations

import json
import types
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, Union, get_args, get_origin

from pydantic import BaseModel
from pydantic.fields import FieldInfo
from pydantic_core import to_jsonable_python

from navbench.spec.algo import AlgoSection
from navbench.spec.run_spec import RunSpec

#: How a bound of a field is written, by the attribute annotated_types gives it.
BOUNDS = (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<="))


@dataclass(frozen=True)
class FieldRow:
    """One field of a spec section: ``key`` as it is written in the section (``reward.time``
    within ``env``), its ``type`` with its bounds, its ``default`` (JSON) and what it means."""

    key: str
    type: str
    default: str
    meaning: str


def spec_fields(algo: str | None = None, env: str | None = None) -> dict[str, list[FieldRow]]:
    """Every section of a run spec and its fields, in the spec's order; under ``algo``, the
    hyperparameters of the registered algorithm ``algo`` (default: the spec's default one);
    under ``env``, the parameters of navbench's world ``env`` (:func:`world_fields`; default:
    the spec's default world, the lattice room)."""
    name = algo or AlgoSection.model_fields["name"].default
    out: dict[str, list[FieldRow]] = {}
    for section, field in RunSpec.model_fields.items():
        out[section] = _model_rows(field.annotation)  # each a section (a pydantic model)
        if section == "algo":  # noise_std is one of the algorithm's hyperparameters
            out[section] = [row for row in out[section] if row.key != "noise_std"]
            out[section] += algo_fields(name)
        if section == "env" and env is not None:
            out[section] = world_fields(env)
    return out


def world_fields(env: str) -> list[FieldRow]:
    """The ``env:`` section's fields for navbench's world ``env`` (a gymnasium id or its short
    name): ``name``, then the world's parameters with its own descriptions and the values a
    spec naming it starts from (the map world's delivery robot's speed, its ``map`` and
    ``stations``, ...). ``ValueError`` naming ``--env`` for an unknown world or another
    package's (whose keys its own documentation gives)."""
    from pydantic import Field, create_model

    from navbench.envs import ENVS
    from navbench.envs.registration import world_config
    from navbench.spec.sections import EnvSection, RewardSection, config_fields

    try:
        config_class = world_config(ENVS.resolve(env))
    except KeyError as error:
        raise ValueError(f"--env: {error.args[0]}") from None
    if config_class is None:
        raise ValueError(
            f"--env: {env} is not one of navbench's worlds; its keys are the ones its"
            " package documents (navbench passes the env: keys a spec sets to it)"
        )
    if ENVS.resolve(env) == EnvSection.model_fields["name"].default:
        return _model_rows(EnvSection)  # the spec's own section: training's obstacle range
    fields = config_fields(config_class)
    reward = Field(default_factory=RewardSection, description=fields["reward"][1].description)
    fields["reward"] = (RewardSection, reward)
    model = create_model("WorldParams", __base__=BaseModel, **fields)
    start = EnvSection(name=env).model_dump(mode="json")  # with the world's own defaults
    name = EnvSection.model_fields["name"]
    first = FieldRow("name", _type_of(name), _shown(ENVS.resolve(env)), name.description or "")
    return [first, *_model_rows(model, values=start)]


def algo_fields(name: str) -> list[FieldRow]:
    """The hyperparameters of the registered algorithm ``name`` (none for a baseline), as its
    ``algo:`` section names them (replay noise: ``noise_std``, ``noise_target``,
    ``noise_clipped``), each with the value the
    algorithm starts from as its default; a field it fixes is said to be fixed."""
    from navbench.agents import ALGOS
    from navbench.agents.registry import NOISE_FIELD, NOISE_KEY, spec_key

    algo = ALGOS.get(name)
    if algo.config is None:
        return []
    start = algo.make_config().model_dump(mode="json")
    rows = []
    for field_name, field in algo.config.model_fields.items():
        key, meaning = spec_key(field_name), field.description or ""
        if field_name == NOISE_FIELD:
            key, meaning = NOISE_KEY, AlgoSection.model_fields[NOISE_KEY].description or ""
        if field_name in algo.fixed:
            meaning = f"{meaning} (fixed by {name})"
        rows.append(FieldRow(key, _type_of(field), _shown(start[field_name]), meaning))
    return rows


def _model_rows(
    model: type[BaseModel], prefix: str = "", values: dict[str, Any] | None = None
) -> list[FieldRow]:
    """The rows of a section's fields, a nested section's (``env.reward``) flattened in; a
    field's default is its value in ``values`` where that holds one (JSON), else its own."""
    rows = []
    for key, field in model.model_fields.items():
        value = (values or {}).get(key)
        if isinstance(field.annotation, type) and issubclass(field.annotation, BaseModel):
            rows += _model_rows(field.annotation, f"{prefix}{key}.", value)
            continue
        default = _shown(
            value if values and key in values else field.get_default(call_default_factory=True)
        )
        rows.append(FieldRow(prefix + key, _type_of(field), default, field.description or ""))
    return rows


def _shown(value: Any) -> str:
    """A default as JSON, a float to 6 significant digits (pi/4 is 0.785398)."""

    def short(item: Any) -> Any:
        if isinstance(item, float):
            return float(f"{item:.6g}")
        return [short(v) for v in item] if isinstance(item, list) else item

    return json.dumps(short(to_jsonable_python(value)))


def _type_of(field: FieldInfo) -> str:
    """A field's type as a spec file writes it, with its bounds: ``float > 0``, ``float in
    [0, 1]``, ``list[int], not empty``."""
    bounds = {a: getattr(m, a) for m in field.metadata for a, _ in BOUNDS if hasattr(m, a)}
    low = next(((a, v) for a, v in bounds.items() if a in ("gt", "ge")), None)
    high = next(((a, v) for a, v in bounds.items() if a in ("lt", "le")), None)
    text = type_name(field.annotation)
    if low is not None and high is not None:
        opening = "(" if low[0] == "gt" else "["
        closing = ")" if high[0] == "lt" else "]"
        text += f" in {opening}{low[1]}, {high[1]}{closing}"
    elif low is not None or high is not None:
        kind, value = low if low is not None else high
        text += f" {dict(BOUNDS)[kind]} {value}"
    length = max((getattr(m, "min_length", 0) or 0 for m in field.metadata), default=0)
    if length:
        text += ", not empty" if length == 1 else f", at least {length} items"
    return text


def type_name(annotation: Any) -> str:
    """``int | tuple[int, int]`` -> ``int | [int, int]``, ``Literal["a", "b"]`` -> ``a | b``,
    ``None`` -> ``null``, ``tuple[int, ...]`` -> ``list[int]``, ``Path`` -> ``path``."""
    origin, args = get_origin(annotation), get_args(annotation)
    if annotation is type(None):
        return "null"
    if origin is Literal:
        return " | ".join(str(arg) for arg in args)
    if origin in (Union, types.UnionType):
        return " | ".join(type_name(arg) for arg in args)
    if origin is list or (origin is tuple and args[1:] == (Ellipsis,)):
        return f"list[{type_name(args[0])}]"
    if origin is tuple:
        return f"[{', '.join(type_name(arg) for arg in args)}]"
    if origin is dict:
        return "mapping"
    if annotation is Path:
        return "path"
    return getattr(annotation, "__name__", str(annotation))
