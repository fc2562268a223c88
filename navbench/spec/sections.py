"""The sections of a run spec other than ``algo``: env, train, eval and tracking (pydantic
models; unknown keys refused, every field typed, bounded and described)."""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

DEFAULT_EXPERIMENT = "navbench"
DEFAULT_RUNS_DIR = Path("runs")


class Section(BaseModel):
    """Base of every spec section: unknown keys refused, assignments validated."""

    model_config = ConfigDict(extra="forbid", validate_assignment=True)


class RewardSection(Section):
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


class EnvSection(Section):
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

        try:
            env_id = ENVS.resolve(name)
        except KeyError as error:
            raise ValueError(error.args[0]) from None
        return name if ":" in name else env_id  # module:id must import its module again

    @model_validator(mode="after")
    def _contract(self) -> EnvSection:
        from navbench.envs.registration import world_config

        config_class = world_config(self.name)
        if config_class is not None:
            params = self.params()
            unknown = sorted(set(params) - set(config_class.__dataclass_fields__))
            if unknown:
                raise ValueError(
                    f"{unknown[0]}: unknown key for {self.name} (see navbench spec schema)"
                )
            try:
                config_class(**params)
            except ValueError as error:
                raise ValueError(str(error)) from None
        return self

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
        Field(ge=1, description="torch threads (default: 1 for one seed, else all cores)"),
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
