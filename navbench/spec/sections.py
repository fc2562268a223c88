"""The sections of a run spec other than ``algo``: env, train, eval and tracking (pydantic
models; unknown keys refused, every field typed, bounded and described)."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path
from typing import Annotated, Any, Literal, get_type_hints

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    create_model,
    field_validator,
    model_validator,
)

from navbench.spec.keys import unknown_key

DEFAULT_EXPERIMENT = "navbench"
DEFAULT_RUNS_DIR = Path("runs")


class Section(BaseModel):
    """Base of every spec section: unknown keys refused, assignments validated."""

    model_config = ConfigDict(extra="forbid", validate_assignment=True)


def config_fields(config: type[Any], defaults: dict[str, Any] | None = None) -> dict[str, Any]:
    """Pydantic fields for a section made from a parameter dataclass's declarations
    (:func:`navbench.envs.config.param`: type, default, description, bounds), with the
    section's own ``defaults`` where they differ."""
    hints = get_type_hints(config)
    out: dict[str, Any] = {}
    for f in dataclasses.fields(config):
        bounds = {k: f.metadata[k] for k in ("gt", "ge", "le") if k in f.metadata}
        description = f.metadata.get("description", "")
        if f.name in (defaults or {}):
            spec = Field((defaults or {})[f.name], description=description, **bounds)
        elif f.default is dataclasses.MISSING:
            spec = Field(default_factory=f.default_factory, description=description, **bounds)
        else:
            spec = Field(f.default, description=description, **bounds)
        out[f.name] = (hints[f.name], spec)
    return out


def _reward_section() -> type[Section]:
    from navbench.envs.config import RewardConfig

    return create_model(  # type: ignore[no-any-return]
        "RewardSection",
        __base__=Section,
        __module__=__name__,
        __doc__="Weights of the shaped reward (see docs/environment.md, 'Reward').",
        **config_fields(RewardConfig),
    )


RewardSection = _reward_section()


class _EnvSectionBase(Section):
    """The training scenarios: the environment and its parameters. navbench's worlds take
    every field below (the environment contract's parameters) plus their own extra keys (e.g.
    ``n_pedestrians`` for ``navbench/IndoorNavDynamic-v0``); another package's environment
    gets only the keys the spec sets."""

    model_config = ConfigDict(extra="allow", validate_assignment=True)

    name: Annotated[
        str,
        Field(
            description="registered gymnasium id with a vector entry point (navbench list envs), "
            "e.g. navbench/IndoorNav-v0, or module:id"
        ),
    ] = "navbench/IndoorNav-v0"

    @field_validator("name")
    @classmethod
    def _known_env(cls, name: str) -> str:
        from navbench.envs import ENVS

        try:
            env_id = ENVS.resolve(name)
        except KeyError as error:
            raise ValueError(error.args[0]) from None
        return name if ":" in name else env_id  # module:id must import its module again

    @model_validator(mode="after")
    def _contract(self) -> EnvSection:
        from navbench.envs.mapworld.occupancy import MapError
        from navbench.envs.registration import world_config

        config_class = world_config(self.name)
        if config_class is not None:
            self._take_world_defaults(config_class)
            params = self.params()
            keys = ["name", *config_class.__dataclass_fields__]
            unknown = [key for key in params if key not in keys]
            if unknown:
                raise ValueError(f"{unknown[0]}: {unknown_key(unknown[0], keys, self.name)}")
            try:
                config_class(**params)
            except MapError as error:  # its line names the file: the field is the map's
                raise ValueError(f"{error.field}: {error}") from None
            except ValueError as error:
                raise ValueError(str(error)) from None
        return self

    def _take_world_defaults(self, config_class: type[Any]) -> None:
        """Fields the spec leaves out take the world's own defaults where it declares other
        ones than IndoorNav's (the map world: a delivery robot's speed, time step, ...), so the
        resolved spec (``spec.yaml``) holds the values the world ran with."""
        from navbench.envs.config import own_defaults

        for key, value in own_defaults(config_class).items():
            if key in self.model_fields_set or key not in type(self).model_fields:
                continue
            if dataclasses.is_dataclass(value):
                value = RewardSection(**dataclasses.asdict(value))
            self.__dict__[key] = value  # a default: not marked as set

    def params(self) -> dict[str, Any]:
        """Keyword parameters for the environment: for navbench's worlds every field but
        ``name`` (and the extra keys), for another package's only the keys the spec sets."""
        from navbench.envs.registration import is_navbench_world

        data = self.model_dump(exclude={"name"})
        if not is_navbench_world(self.name):
            data = {
                k: v
                for k, v in data.items()
                if k in self.model_fields_set or k in (self.model_extra or {})
            }
        if isinstance(data.get("n_obstacles"), list):
            data["n_obstacles"] = tuple(data["n_obstacles"])
        return data


def _env_section() -> type[_EnvSectionBase]:
    from navbench.envs.config import IndoorNavConfig

    fields = config_fields(IndoorNavConfig, {"n_obstacles": (100, 200)})  # training draws
    description = fields["reward"][1].description
    fields["reward"] = (
        RewardSection,
        Field(default_factory=RewardSection, description=description),
    )
    # a map world's size is its map's: its resolved spec holds none
    fields["arena_size"] = (tuple[float, float] | None, fields["arena_size"][1])
    order = ["n_obstacles", *(name for name in fields if name != "n_obstacles")]
    return create_model(  # type: ignore[no-any-return]
        "EnvSection",
        __base__=_EnvSectionBase,
        __module__=__name__,
        __doc__=_EnvSectionBase.__doc__,
        **{name: fields[name] for name in order},
    )


#: The ``env:`` section: ``name`` and IndoorNav's parameters as :mod:`navbench.envs.config`
#: declares them (one source: defaults, descriptions, bounds), training drawing 100-200
#: obstacles per episode.
EnvSection = _env_section()


class TrainSection(Section):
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
        Field(
            ge=1,
            description="torch threads (default: chosen by timing the run's own steps at 1,"
            " half and all cores, checked again every 10 000 steps)",
        ),
    ] = None
    device: Annotated[
        str,
        Field(description="where the agents learn: cpu, or cuda (a GPU; the env stays on the CPU)"),
    ] = "cpu"

    @field_validator("device")
    @classmethod
    def _device(cls, device: str) -> str:
        if re.fullmatch(r"cpu|cuda(:[0-9]+)?", device) is None:
            raise ValueError(f"must be cpu or cuda (cuda:N picks a GPU), got {device!r}")
        return device

    @field_validator("seeds")
    @classmethod
    def _distinct(cls, seeds: list[int]) -> list[int]:
        if len(set(seeds)) != len(seeds):
            raise ValueError(f"seeds must be distinct, got {seeds}")
        if any(s < 0 for s in seeds):
            raise ValueError(f"seeds must be >= 0, got {seeds}")
        return seeds


class EvalSection(Section):
    """Defaults of ``navbench evaluate`` (held-out scenarios, the same for every algorithm)."""

    episodes: Annotated[int, Field(ge=1, description="episodes per scenario")] = 1000
    obstacles: Annotated[
        list[Annotated[int, Field(ge=0)]], Field(min_length=1, description="obstacle counts")
    ] = [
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


class TrackingSection(Section):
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
    run_name: Annotated[
        str | None,
        Field(
            description="MLflow run name of the parent run ({variant}: the algorithm's label, "
            "e.g. dl-td3; default {variant}-train)"
        ),
    ] = None
    max_outage_s: Annotated[
        float,
        Field(
            ge=0,
            description="seconds a training waits out a tracking server that does not answer "
            "(metrics buffered) before it stops with its checkpoint for --resume",
        ),
    ] = 3600.0
    group: Annotated[
        str | None,
        Field(
            description="report group: runs of one group are one report row with all their "
            "seeds, whatever their names and specs (default: same name and spec apart from seeds)"
        ),
    ] = None

    @field_validator("tracking_uri")
    @classmethod
    def _scheme(cls, uri: str | None) -> str | None:
        from navbench.tracking import scheme_problem

        problem = None if uri is None else scheme_problem(uri)
        if problem is not None:
            raise ValueError(problem)
        return uri
