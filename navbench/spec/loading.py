"""Loading a run spec: the file (YAML or TOML), ``--set`` overrides and shortcut flags, then
validation with one line per problem (``section.field: what is wrong``)."""

from __future__ import annotations

import copy
import json
import math
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any, get_args

import tomllib
import yaml
from pydantic import BaseModel, ValidationError

from navbench.spec.keys import SCHEMA_HINT, unknown_key
from navbench.spec.run_spec import RunSpec


class SpecError(ValueError):
    """A spec problem, already phrased as lines ``field: message``."""

    def __init__(self, lines: Iterable[str]) -> None:
        self.lines = list(lines)
        super().__init__("\n".join(self.lines))


def read_spec_file(path: str | Path) -> dict[str, Any]:
    """The raw mapping in a YAML (``.yaml``/``.yml``) or TOML (``.toml``) spec file."""
    file = Path(path)
    try:
        text = file.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SpecError([f"spec file: {file} does not exist"]) from None
    except OSError as error:
        raise SpecError([f"spec file: cannot read {file} ({error.strerror or error})"]) from None
    try:
        data = tomllib.loads(text) if file.suffix == ".toml" else yaml.safe_load(text)
    except (yaml.YAMLError, tomllib.TOMLDecodeError) as error:
        first = str(error).strip().splitlines()[0]
        raise SpecError(
            [f"spec file: {file} is not valid {file.suffix[1:] or 'YAML'} ({first})"]
        ) from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise SpecError(
            [f"spec file: {file} must hold a mapping of sections, not {type(data).__name__}"]
        )
    return data


def parse_set(assignment: str) -> tuple[list[str], Any]:
    """``"section.field=value"`` -> (``["section", "field"]``, value parsed as a YAML scalar)."""
    key, sep, raw = assignment.partition("=")
    parts = key.strip().split(".")
    if not sep or len(parts) < 2 or not all(p.strip() for p in parts):
        raise SpecError([f"--set: expected section.field=value, got {assignment!r}"])
    try:
        value = yaml.safe_load(raw) if raw.strip() else ""
    except yaml.YAMLError:
        value = raw
    return [p.strip() for p in parts], value


def apply_overrides(
    data: dict[str, Any], assignments: Iterable[tuple[list[str], Any]]
) -> dict[str, Any]:
    """``data`` with each ``(path, value)`` set (sections created as needed)."""
    out = json.loads(json.dumps(data, default=str))
    for path, value in assignments:
        node = out
        for part in path[:-1]:
            child = node.get(part)
            if child is None:
                child = node[part] = {}
            if not isinstance(child, dict):
                raise SpecError([f"--set: {'.'.join(path)}: {part} is not a section"])
            node = child
        node[path[-1]] = value
    return out


def build_spec(data: Mapping[str, Any]) -> RunSpec:
    """Validate ``data`` into a :class:`RunSpec`; raises :class:`SpecError` with one line per
    problem, every problem of every section at once."""
    try:
        return RunSpec.model_validate(dict(data))
    except ValidationError as error:
        raise SpecError(_every_problem(data, error)) from None


def _every_problem(data: Mapping[str, Any], error: ValidationError) -> list[str]:
    """All of ``data``'s problems, ordered by section. pydantic runs a section's own checks
    (the algorithm's hyperparameters, the world's contract) only once its fields are valid,
    and those checks stop at their first problem; so each field found bad is set aside and
    the rest validated again, until it validates or nothing more can be set aside."""
    rest = copy.deepcopy(dict(data))
    found: dict[str, int] = {}  # line -> its section's rank
    order = list(RunSpec.model_fields)
    current: ValidationError | None = error
    aside: set[tuple[str, ...]] = set()  # a field set aside takes its default: not the user's
    while current is not None:
        problems = [(p, m) for p, m in validation_problems(current, RunSpec) if p not in aside]
        for path, message in problems:
            rank = order.index(path[0]) if path and path[0] in order else len(order)
            found.setdefault(_line(path, message), rank)
        aside |= {path for path, _ in problems}
        if not any([_set_aside(rest, path) for path, _ in problems]):
            break
        try:
            RunSpec.model_validate(rest)
            current = None
        except ValidationError as again:
            current = again
    return sorted(found, key=found.__getitem__)  # stable: in the order found within a section


def _set_aside(data: dict[str, Any], path: tuple[str, ...]) -> bool:
    """Remove the key at ``path`` from ``data`` (a section whose ``name`` is bad, or whose
    problem names no key of it, goes whole: its keys are checked against its name); whether
    anything was removed."""
    if len(path) == 2 and path[1] == "name":
        path = path[:1]
    node: Any = data
    for i, part in enumerate(path):
        if not isinstance(node, dict) or part not in node:
            break
        if i == len(path) - 1 or not isinstance(node[part], dict):
            del node[part]
            return True
        node = node[part]
    if path and path[0] in data:
        del data[path[0]]
        return True
    return False


def _line(path: tuple[str, ...], message: str) -> str:
    return f"{'.'.join(path) or 'spec'}: {message}"


def format_validation_error(
    error: ValidationError,
    model: type[BaseModel] | None = None,
    owner: str = "the spec",
    see: str | None = SCHEMA_HINT,
) -> list[str]:
    """One line per pydantic error: ``section.field: message`` (an unknown key of ``model``,
    the model validated, with the nearest known key and the list of them)."""
    problems = validation_problems(error, model, owner, see)
    return list(dict.fromkeys(_line(path, message) for path, message in problems))


def validation_problems(
    error: ValidationError,
    model: type[BaseModel] | None = None,
    owner: str = "the spec",
    see: str | None = SCHEMA_HINT,
) -> list[tuple[tuple[str, ...], str]]:
    """``(path, message)`` per pydantic error, ``path`` the keys to the bad field (``owner``
    names ``model`` in the message of an unknown key at its top level)."""
    problems = []
    for item in error.errors():
        loc = [str(p) for p in item["loc"] if not str(p).startswith(("function-after", "tuple["))]
        path = tuple(p for p in loc if p not in ("int", "tuple[int, int]", "list[int]"))
        message = item["msg"]
        if item["type"] == "extra_forbidden":
            keys = _keys_at(model, path[:-1])
            if keys is None:
                message = "unknown key (see navbench spec schema for the allowed ones)"
            else:
                section = f"the {'.'.join(path[:-1])} section" if path[:-1] else owner
                message = unknown_key(path[-1], keys, section, see)
        message = message.removeprefix("Value error, ")
        # a contract error "field: message" raised for the whole section names its field
        head, sep, rest = message.partition(": ")
        if sep and head.replace("_", "").replace(".", "").isalnum() and " " not in head:
            path, message = (*path, *head.split(".")), rest
        problems.append((path, message))
    return problems


def _keys_at(model: type[BaseModel] | None, path: tuple[str, ...]) -> list[str] | None:
    """The field names of the section of ``model`` at ``path`` (None if not a section)."""
    for part in path:
        field = model.model_fields.get(part) if model is not None else None
        if field is None:
            return None
        candidates = [field.annotation, *get_args(field.annotation)]
        model = next(
            (c for c in candidates if isinstance(c, type) and issubclass(c, BaseModel)), None
        )
    return list(model.model_fields) if model is not None else None


def load_spec(
    path: str | Path | None = None,
    sets: Iterable[str] = (),
    shortcuts: Mapping[str, Any] | None = None,
) -> RunSpec:
    """The spec in ``path`` (or the defaults), with ``--set`` assignments and shortcut values
    (``{"algo.name": "td3", ...}``, None values ignored) applied, validated."""
    data = read_spec_file(path) if path is not None else {}
    assignments = [parse_set(s) for s in sets]
    assignments += [(k.split("."), v) for k, v in (shortcuts or {}).items() if v is not None]
    return build_spec(apply_overrides(data, assignments))


def parse_obstacles(text: str) -> int | list[int]:
    """``"150"`` -> 150, ``"100-200"`` -> [100, 200] (the ``--obstacles`` shortcut)."""
    raw = text.strip()
    try:
        if "-" in raw[1:]:
            low, high = raw.split("-", 1)
            return [int(low), int(high)]
        return int(raw)
    except ValueError:
        raise SpecError(
            [f"--obstacles: expected a count like 150 or a range like 100-200, got {text!r}"]
        ) from None


def parse_int_list(text: str, option: str) -> list[int]:
    """``"0,1,2"`` -> [0, 1, 2]."""
    try:
        values = [int(p) for p in text.split(",") if p.strip()]
    except ValueError:
        values = []
    if not values:
        raise SpecError([f"{option}: expected comma-separated integers, got {text!r}"])
    return values


def parse_float_list(text: str, option: str) -> list[float]:
    """``"0,0.1,0.2"`` -> [0.0, 0.1, 0.2]."""
    try:
        values = [float(p) for p in text.split(",") if p.strip()]
    except ValueError:
        values = []
    if not values or any(not math.isfinite(v) for v in values):
        raise SpecError([f"{option}: expected comma-separated numbers, got {text!r}"])
    return values
