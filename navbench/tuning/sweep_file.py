"""Sweep files: the base spec, ``set`` overrides, the search space over any spec field (or a
grid: a campaign), the per-trial budget, the sampler's seed and the pruner; checked against the
spec before anything runs.

A *campaign* is a sweep with ``grid:`` instead of ``space:``: every combination of the listed
values of any spec fields (algorithms and seeds included) is one trial, each a training run
named as a plain ``navbench train`` would name it, so runs of one configuration with different
seeds make one report row. N machines running the same ``navbench sweep`` command against one
storage share the grid; a finished grid point is never run again."""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from navbench.evaluation.conditions import plan_conditions
from navbench.spec import (
    EvalSection,
    RunSpec,
    SpecError,
    apply_overrides,
    build_spec,
    format_validation_error,
    read_spec_file,
)


class Param(BaseModel):
    """One dimension of the search space."""

    model_config = ConfigDict(extra="forbid")
    type: Literal["float", "int", "categorical"]
    low: float | None = None
    high: float | None = None
    log: bool = False
    choices: list[Any] | None = None

    @model_validator(mode="after")
    def _complete(self) -> Param:
        if self.type == "categorical":
            if not self.choices:
                raise ValueError("a categorical parameter needs choices")
        elif self.low is None or self.high is None or not self.low <= self.high:
            raise ValueError(f"a {self.type} parameter needs low <= high")
        elif self.log and self.low <= 0:
            raise ValueError("a log-scaled parameter needs low > 0")
        return self

    def values(self) -> list[Any]:
        """The extreme values (used to check that the spec accepts the range)."""
        if self.type == "categorical":
            return list(self.choices or [])
        cast = int if self.type == "int" else float
        return [cast(self.low), cast(self.high)]


class SweepSpec(BaseModel):
    """A sweep: base spec, search space (or grid), budget, sampler and pruner."""

    model_config = ConfigDict(extra="forbid")
    base: Annotated[str | None, Field(description="base spec file (relative to the sweep file)")]
    set: Annotated[dict[str, Any], Field(description="overrides of the base (field: value)")] = {}
    space: Annotated[dict[str, Param], Field(description="field -> distribution")] = {}
    grid: Annotated[
        dict[str, list[Any]], Field(description="a campaign: field -> the values to combine")
    ] = {}
    evaluate: Annotated[
        bool | list[EvalSection],
        Field(
            description="evaluate each complete trial: true (its eval: section) or a list of "
            "evaluations, each an eval: section of its own (conditions and episodes)"
        ),
    ] = False
    episodes: Annotated[int | None, Field(ge=1, description="training episodes per trial")] = None
    direction: Literal["maximize", "minimize"] = "maximize"
    study: Annotated[str, Field(min_length=1, description="optuna study name")] = "navbench-sweep"
    sampler_seed: Annotated[int, Field(description="seed of the TPE sampler")] = 0
    n_startup_trials: Annotated[int, Field(ge=0, description="trials before TPE and pruning")] = 5
    prune: Annotated[bool, Field(description="prune on the validation curve (false: never)")] = True
    pruner: Annotated[
        Literal["median", "hyperband"], Field(description="how trials are compared")
    ] = "median"
    min_resource: Annotated[
        int | None, Field(ge=1, description="hyperband: first rung, episodes (validate_every)")
    ] = None
    max_resource: Annotated[
        int | None, Field(ge=1, description="hyperband: last rung, episodes (the trial budget)")
    ] = None
    reduction_factor: Annotated[
        int, Field(ge=2, description="hyperband: 1/eta of the trials go on at each rung")
    ] = 3
    dead_worker_s: Annotated[
        int,
        Field(ge=2, description="seconds without a heartbeat before a trial's worker is dead"),
    ] = 120

    @model_validator(mode="after")
    def _space_or_grid(self) -> SweepSpec:
        if bool(self.space) == bool(self.grid):
            raise ValueError("give space: (a search) or grid: (a campaign), exactly one of them")
        empty = [name for name, values in self.grid.items() if not values]
        if empty:
            raise ValueError(f"grid: {empty[0]} lists no values")
        for i, plan in enumerate(self.evaluations):
            if plan is not None:  # refused now, not after a whole training
                try:
                    plan_conditions(plan)
                except ValueError as error:
                    raise ValueError(f"evaluate: entry {i + 1}: {error}") from None
        return self

    @property
    def evaluations(self) -> list[EvalSection | None]:
        """The evaluations of a complete trial, in order (``None``: the run's ``eval:``
        section); empty when trials are not evaluated."""
        if self.evaluate is True:
            return [None]
        return list(self.evaluate or [])

    @property
    def grid_size(self) -> int:
        """Trials of a campaign: the number of combinations of its grid (0 for a search)."""
        return math.prod(len(values) for values in self.grid.values()) if self.grid else 0


def load_sweep(
    path: str | Path, study: str | None = None, episodes: int | None = None
) -> tuple[SweepSpec, RunSpec]:
    """The sweep in ``path`` (``study`` and ``episodes`` override the file's) and its base
    spec; every search dimension is checked against the spec (both ends of each range must
    validate). Raises :class:`SpecError`."""
    raw = read_spec_file(path)
    if study is not None:
        raw["study"] = study
    if episodes is not None:
        raw["episodes"] = episodes
    try:
        sweep = SweepSpec.model_validate(raw)
    except ValidationError as error:
        lines = format_validation_error(error, SweepSpec, owner="a sweep file", see=None)
        raise SpecError([f"sweep.{line}" for line in lines]) from None
    base_data = _base_data(sweep, Path(path))
    overrides = [(k.split("."), v) for k, v in sweep.set.items()]
    if sweep.episodes is not None:
        overrides.append((["train", "episodes"], sweep.episodes))
    base_data = apply_overrides(base_data, overrides)
    try:
        base = build_spec(base_data)
    except SpecError as error:  # a key of the sweep file's set: is named as the file's
        set_keys = tuple(f"{key}:" for key in sweep.set)
        raise SpecError(
            [f"sweep.set.{line}" if line.startswith(set_keys) else line for line in error.lines]
        ) from None
    if sweep.prune and sweep.pruner == "hyperband" and not sweep.grid:
        _resolve_rungs(sweep, base)
    _check_dimensions(sweep, base_data, base)
    return sweep, base


def _base_data(sweep: SweepSpec, path: Path) -> dict[str, Any]:
    """The raw base spec a sweep file names (``base:``, relative to the file's folder; none:
    navbench's defaults); :class:`SpecError` naming ``sweep.base`` for a file not there."""
    if sweep.base is None:
        return {}
    relative = not Path(sweep.base).is_absolute()
    base_path = path.parent / sweep.base if relative else Path(sweep.base)
    if not base_path.is_file():
        what = "is a folder, not a spec file" if base_path.is_dir() else "does not exist"
        where = f" (read from the sweep file's folder: {base_path})" if relative else ""
        raise SpecError([f"sweep.base: {sweep.base} {what}{where}"])
    return read_spec_file(base_path)


#: The fields that decide whether a spec can train at all (a baseline does not; a GPU must
#: be there).
TRAINABILITY = ("algo.name", "train.device")


def _check_dimensions(sweep: SweepSpec, base_data: dict[str, Any], base: RunSpec) -> None:
    """Every value of every search dimension and grid field must make a valid spec over the
    base, and every trial one that learns, on a device this machine has: refused before any
    trial, not by each trial in turn. Raises :class:`SpecError`."""
    from navbench.training.run import check_learns

    checks = {name: param.values() for name, param in sweep.space.items()} | sweep.grid
    for name, values in checks.items():
        where = "grid" if name in (sweep.grid or {}) else "space"
        for value in values:
            try:
                spec = build_spec(apply_overrides(base_data, [(name.split("."), value)]))
            except SpecError as error:
                raise SpecError([f"sweep.{where}.{name}: {line}" for line in error.lines]) from None
            if name in TRAINABILITY:
                try:
                    check_learns(spec)
                except SpecError as error:  # the grid's value, or the base's own field
                    raise SpecError(
                        [f"sweep.{where}.{name}: {line}" if line.startswith(f"{name}:") else line
                         for line in error.lines]
                    ) from None  # fmt: skip
    if not set(checks) & set(TRAINABILITY):
        check_learns(base)  # one line naming the base's field


def _resolve_rungs(sweep: SweepSpec, base: RunSpec) -> None:
    """Fill in Hyperband's first and last rung (episodes) and check them against the
    validations trials report at; raises :class:`SpecError`."""
    every, budget = base.train.validate_every, base.train.episodes
    if every == 0:
        raise SpecError(
            [
                "sweep.pruner: hyperband compares trials at their validations; set "
                "train.validate_every (e.g. in the sweep's set:)"
            ]
        )
    sweep.min_resource = sweep.min_resource or every
    sweep.max_resource = sweep.max_resource or budget
    for name in ("min_resource", "max_resource"):
        value = getattr(sweep, name)
        if value % every or value > budget:
            raise SpecError(
                [
                    f"sweep.{name}: {value} episodes must be a multiple of train.validate_every "
                    f"({every}) and at most the trial budget ({budget})"
                ]
            )
    if sweep.min_resource >= sweep.max_resource:
        raise SpecError(["sweep.min_resource: must be below max_resource (the last rung)"])


def trial_spec(base: RunSpec, values: Mapping[str, Any], run_name: str | None) -> RunSpec:
    """``base`` with the sampled ``values`` (``{"algo.actor_lr": 3e-4, ...}``) applied and
    ``run_name`` (None: the base's, else named as ``navbench train`` names runs)."""
    data = base.model_dump(mode="json")
    overrides = [(k.split("."), v) for k, v in values.items()]
    if run_name is not None:
        overrides.append((["tracking", "run_name"], run_name))
    return build_spec(apply_overrides(data, overrides))


def suggest(trial: Any, sweep: SweepSpec) -> dict[str, Any]:
    """One value per search dimension (or grid field), drawn by the optuna ``trial``. A grid
    field is suggested as the index of its value, so any value (a list of seeds) can be one."""
    values: dict[str, Any] = {}
    for name, choices in sweep.grid.items():
        values[name] = choices[trial.suggest_categorical(name, list(range(len(choices))))]
    for name, p in sweep.space.items():
        if p.type == "categorical":
            values[name] = trial.suggest_categorical(name, p.choices)
        elif p.type == "int":
            values[name] = trial.suggest_int(name, int(p.low or 0), int(p.high or 0), log=p.log)
        else:
            values[name] = trial.suggest_float(
                name, float(p.low or 0), float(p.high or 0), log=p.log
            )
    return values
