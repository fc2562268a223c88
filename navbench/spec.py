"""RunSpec: everything one ``navbench train`` invocation does, validated by pydantic.

A spec has five sections -- ``env``, ``algo``, ``train``, ``eval``, ``tracking`` -- loaded from a
YAML or TOML file, then changed by ``--set section.field=value`` overrides and the CLI's
shortcut flags. Unknown keys are refused; every field is typed, bounded and described
(``navbench spec schema`` writes the JSON schema). Errors come back as one line per bad field,
``section.field: what is wrong``.

This module imports neither torch nor mlflow.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Annotated, Any, Literal

import tomllib
import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

DEFAULT_EXPERIMENT = "navbench"
DEFAULT_RUNS_DIR = Path("runs")


class SpecError(ValueError):
    """A spec problem, already phrased as lines ``field: message``."""

    def __init__(self, lines: Iterable[str]) -> None:
        self.lines = list(lines)
        super().__init__("\n".join(self.lines))


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", validate_assignment=True)


class RewardSection(_Section):
    """Weights of the shaped reward (see the README's reward table)."""

    progress: Annotated[
        float, Field(ge=0, description="reward per metre gained toward the goal")
    ] = 1.0
    proximity: Annotated[float, Field(ge=0, description="weight of the near-obstacle penalty")] = (
        0.5
    )
    proximity_distance: Annotated[
        float, Field(gt=0, description="clearance (m) under which the penalty starts")
    ] = 1.0
    success: Annotated[float, Field(ge=0, description="bonus on reaching the goal")] = 100.0
    collision: Annotated[float, Field(ge=0, description="penalty on contact")] = 100.0
    time: Annotated[float, Field(ge=0, description="cost paid every step")] = 0.05


class EnvSection(_Section):
    """The training scenarios (parameters of the environment contract)."""

    name: Annotated[str, Field(description="registered environment (navbench list envs)")] = (
        "IndoorNav-v0"
    )
    n_obstacles: Annotated[
        int | tuple[int, int],
        Field(
            description="cylinders per episode: a count, or a [low, high] range drawn per episode"
        ),
    ] = (100, 200)
    arena_size: Annotated[tuple[float, float], Field(description="arena width, height (m)")] = (
        60.0,
        60.0,
    )
    obstacle_radius: Annotated[float, Field(gt=0, description="cylinder radius (m)")] = 1.0
    lattice_pitch: Annotated[float, Field(gt=0, description="obstacle lattice pitch (m)")] = 3.0
    robot_radius: Annotated[float, Field(gt=0, description="robot disc radius (m)")] = 0.25
    max_speed: Annotated[float, Field(gt=0, description="top speed (m/s)")] = 2.0
    dt: Annotated[float, Field(gt=0, description="time step (s)")] = 1.0
    max_accel: Annotated[
        float, Field(gt=0, description="speed change per step at |a0| = 1 (m/s^2)")
    ] = 1.0
    max_turn: Annotated[
        float, Field(gt=0, description="heading change per step at |a1| = 1 (rad)")
    ] = math.pi / 4
    spawn_clearance: Annotated[
        float, Field(ge=0, description="spare clearance at start/goal (m)")
    ] = 0.5
    min_start_goal_distance: Annotated[
        float, Field(ge=0, description="least start-goal distance (m)")
    ] = 50.0
    goal_tolerance: Annotated[float, Field(gt=0, description="success radius (m)")] = 1.0
    max_steps: Annotated[int, Field(ge=1, description="time limit (steps)")] = 300
    n_rays: Annotated[int, Field(ge=2, description="range sensors over the front half-plane")] = 12
    sensor_range: Annotated[float, Field(gt=0, description="sensor range (m)")] = 10.0
    sensor_noise_std: Annotated[
        float, Field(ge=0, description="Gaussian noise on the normalised readings")
    ] = 0.0
    action_fault: Annotated[
        Literal["none", "delay", "runaway"], Field(description="actuation fault mode")
    ] = "none"
    action_fault_prob: Annotated[
        float, Field(ge=0, le=1, description="per-step probability of the fault")
    ] = 0.0
    reward: RewardSection = Field(default_factory=RewardSection)

    @field_validator("name")
    @classmethod
    def _known_env(cls, name: str) -> str:
        from navbench.envs import ENVS

        known = ENVS.names()
        if name not in known:
            raise ValueError(f"unknown environment {name!r}; known: {', '.join(known)}")
        return name

    @model_validator(mode="after")
    def _contract(self) -> EnvSection:
        from navbench.envs.config import IndoorNavConfig

        if self.name == "IndoorNav-v0":
            try:
                IndoorNavConfig(**self.params())
            except ValueError as error:
                raise ValueError(str(error)) from None
        return self

    def params(self) -> dict[str, Any]:
        """Keyword parameters for the environment (everything but ``name``)."""
        data = self.model_dump(exclude={"name"})
        if isinstance(data["n_obstacles"], list):
            data["n_obstacles"] = tuple(data["n_obstacles"])
        return data


class AlgoSection(_Section):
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

        if name not in ALGOS:
            raise ValueError(f"unknown algorithm {name!r}; known: {', '.join(ALGOS.names())}")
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
            raise ValueError(f"{self.name} is a baseline and takes no hyperparameters")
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
        overrides = self.overrides()
        for key in overrides:
            if key == NOISE_FIELD and key not in fields:
                raise ValueError(f"{NOISE_KEY}: {self.name} has no replay to add noise to")
            if key not in fields:
                raise ValueError(
                    f"{key}: unknown key for {self.name} (its keys: {', '.join(fields)}; "
                    "see navbench spec schema)"
                )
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


class TrainSection(_Section):
    """How long and with which seeds to train, and how often to validate and checkpoint."""

    episodes: Annotated[int, Field(ge=1, description="training episodes per seed")] = 10_000
    seeds: Annotated[
        list[int], Field(min_length=1, description="one agent per seed, trained together")
    ] = [
        0,
        1,
        2,
    ]
    robots_per_agent: Annotated[
        int, Field(ge=1, description="robots each agent drives at once")
    ] = 1
    validate_every: Annotated[
        int, Field(ge=0, description="episodes between validation runs (0 = only at the end)")
    ] = 500
    validation_episodes: Annotated[
        int, Field(ge=1, description="fixed validation scenarios per validation run")
    ] = 100
    checkpoint_every: Annotated[
        int, Field(ge=1, description="vector-env steps between checkpoints")
    ] = 20_000
    threads: Annotated[
        int | None,
        Field(ge=1, description="torch threads (default: 1 below 4 seeds, else all cores)"),
    ] = None

    @field_validator("seeds")
    @classmethod
    def _distinct(cls, seeds: list[int]) -> list[int]:
        if len(set(seeds)) != len(seeds):
            raise ValueError(f"seeds must be distinct, got {seeds}")
        if any(s < 0 for s in seeds):
            raise ValueError(f"seeds must be >= 0, got {seeds}")
        return seeds


class EvalSection(_Section):
    """Defaults of ``navbench evaluate`` (held-out scenarios, the same for every algorithm)."""

    episodes: Annotated[int, Field(ge=1, description="episodes per scenario")] = 1000
    obstacles: Annotated[list[int], Field(min_length=1, description="obstacle counts")] = [
        100,
        150,
        200,
    ]
    fault: Annotated[Literal["none", "delay", "runaway"], Field(description="fault mode")] = "none"
    fault_probs: Annotated[list[float], Field(min_length=1, description="fault probabilities")] = [
        0.0
    ]
    sensor_noise: Annotated[list[float], Field(min_length=1, description="sensor noise stds")] = [
        0.0
    ]


class TrackingSection(_Section):
    """Where runs are recorded."""

    experiment: Annotated[str, Field(min_length=1, description="MLflow experiment name")] = (
        DEFAULT_EXPERIMENT
    )
    tracking_uri: Annotated[
        str | None,
        Field(
            description="MLflow tracking URI (default: MLFLOW_TRACKING_URI, else sqlite under out)"
        ),
    ] = None
    out: Annotated[
        Path, Field(description="folder for the local store, checkpoints and artifacts")
    ] = DEFAULT_RUNS_DIR
    run_name: Annotated[str | None, Field(description="MLflow run name of the parent run")] = None


class RunSpec(_Section):
    """A complete training run: env, algorithm, training, evaluation and tracking."""

    env: EnvSection = Field(default_factory=EnvSection)
    algo: AlgoSection = Field(default_factory=AlgoSection)
    train: TrainSection = Field(default_factory=TrainSection)
    eval: EvalSection = Field(default_factory=EvalSection)
    tracking: TrackingSection = Field(default_factory=TrackingSection)

    def to_yaml(self) -> str:
        """The resolved spec as YAML (loadable by :func:`load_spec`)."""
        return yaml.safe_dump(self.model_dump(mode="json"), sort_keys=False)

    def flat(self) -> dict[str, str]:
        """``{"section.field": value}`` strings (MLflow params)."""
        out: dict[str, str] = {}

        def walk(prefix: str, value: Any) -> None:
            if isinstance(value, dict):
                for key, item in value.items():
                    walk(f"{prefix}.{key}" if prefix else key, item)
            else:
                out[prefix] = json.dumps(value) if isinstance(value, (list, dict)) else str(value)

        walk("", self.model_dump(mode="json"))
        return out


def spec_json_schema() -> dict[str, Any]:
    """The JSON schema of a run spec, with ``algo`` as one alternative per registered
    algorithm (``name`` fixed, its config's own fields with the values it starts from;
    ``noise_std`` for replay noise; fields the algorithm fixes left out)."""
    from navbench.agents import ALGOS
    from navbench.agents.registry import NOISE_FIELD, NOISE_KEY

    schema = RunSpec.model_json_schema()
    defs = schema.setdefault("$defs", {})
    common = AlgoSection.model_json_schema()["properties"]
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
                if field in algo.fixed:
                    continue
                key = NOISE_KEY if field == NOISE_FIELD else field
                props[key] = {**field_schema, "default": start[field]}
        choices.append(
            {
                "title": entry.name,
                "description": entry.description,
                "type": "object",
                "properties": props,
                "additionalProperties": False,
            }
        )
    defs["AlgoSection"] = {
        "title": "AlgoSection",
        "description": AlgoSection.__doc__,
        "oneOf": choices,
    }
    return schema


# ----------------------------------------------------------------------------------- loading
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
    problem."""
    try:
        return RunSpec.model_validate(dict(data))
    except ValidationError as error:
        raise SpecError(format_validation_error(error)) from None


def format_validation_error(error: ValidationError) -> list[str]:
    """One line per pydantic error: ``section.field: message``."""
    lines = []
    for item in error.errors():
        loc = [str(p) for p in item["loc"] if not str(p).startswith(("function-after", "tuple["))]
        loc = [p for p in loc if p not in ("int", "tuple[int, int]", "list[int]")]
        where = ".".join(loc) or "spec"
        message = item["msg"]
        if item["type"] == "extra_forbidden":
            message = "unknown key (see navbench spec schema for the allowed ones)"
        message = message.removeprefix("Value error, ")
        # a contract error "field: message" raised for the whole section names its field
        head, sep, rest = message.partition(": ")
        if sep and head.replace("_", "").replace(".", "").isalnum() and " " not in head:
            where, message = f"{where}.{head}", rest
        lines.append(f"{where}: {message}")
    return list(dict.fromkeys(lines))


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
