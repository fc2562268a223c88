"""What ``navbench evaluate TARGET`` evaluates: policy files, checkpoints, training runs
(by id, ``latest`` or ``latest:<run name>``: :mod:`navbench.evaluation.run_targets`) and
baselines, and where their results go in MLflow (each seed's run for a training run, a run of
its own for a baseline).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from navbench.envs.mapworld.launch_folder import LAUNCH_DIR_KEY, search_also
from navbench.envs.mapworld.occupancy import MapError
from navbench.evaluation.world_label import EVAL_ENV_TAG, world_label  # noqa: F401 (their home before 0.4)
from navbench.tracking import KIND_TAG, Tracker, TrackingError, git_commit
from navbench.training.run import (  # noqa: F401 (latest_training_run: its home before 0.3)
    latest_training_run,
    resolve_latest,
)

#: The file or ``module:function`` behind an external agent's evaluation run.
SOURCE_TAG = "navbench.source"


@dataclass
class EvaluationTarget:
    """What ``navbench evaluate TARGET`` resolved to."""

    agents: list[Any]
    env_params: dict[str, Any]
    env_name: str
    parent_run_id: str | None
    tracker: Tracker | None
    own_run: bool = False  # a baseline's evaluation run, finished once the results are in
    kind: str = "train"  # "train", "baseline" or "external" (an agent navbench did not train)
    eval_defaults: Any = None  # a training run's EvalSection (its spec's eval: block)
    source: str = ""  # an external agent's file or module:function
    experiment: str | None = None  # the MLflow experiment it was trained in, where known
    trained_maps: Any = None  # a trained agent's own maps (its world's map), before --maps


def resolve_target(target: str, tracking_uri: str | None, out: Path) -> EvaluationTarget:
    """A policy file, a trainer checkpoint (all its agents), an MLflow training run id (parent:
    every seed; child: that seed), ``latest`` (the newest finished training run) or
    ``latest:<run name>`` (the newest finished training run of that name). Raises
    :class:`TrackingError` if it is none."""
    from navbench.evaluation.outside import looks_like_callable

    path = Path(target)
    if path.is_file() and path.suffix == ".zip":
        return external_target(target)
    if path.is_file():
        return file_target(path)
    if looks_like_callable(target):
        return external_target(target)
    if path.suffix in (".pt", ".pth") or "/" in target:
        raise TrackingError(f"TARGET: no file {target}")
    from navbench.evaluation.run_targets import run_target

    tracker = Tracker.connect(tracking_uri, out, create=False)
    return run_target(tracker, resolve_latest(tracker, target))


def file_target(path: Path) -> EvaluationTarget:
    """A policy file (one agent) or a trainer checkpoint (every agent, on its training
    environment)."""
    from navbench.evaluation.conditions import Agent
    from navbench.training.checkpoints import (
        env_params_from_file,
        is_trainer_state,
        load_checkpoint,
        load_policy,
    )

    state = load_checkpoint(path)
    if is_trainer_state(state):
        agents = [
            Agent(state["algo"], seed, load_policy(path, agent=i))
            for i, seed in enumerate(state["seeds"])
        ]
        search_also(state.get(LAUNCH_DIR_KEY))  # where a relative map entry is found
        env = env_params_from_file(state["env_params"])
        return EvaluationTarget(agents, env, state.get("env_name", "IndoorNav-v0"), None, None)
    policy = load_policy(path)
    seed = policy.metadata.get("seed")
    # the world it was trained in (policy files of navbench 0.1 carry none: the default world)
    env = env_params_from_file(policy.metadata.get("env_params") or {})
    search_also(policy.metadata.get(LAUNCH_DIR_KEY))
    world = str(policy.metadata.get("env") or "IndoorNav-v0")
    target = EvaluationTarget([Agent(policy.algo, seed, policy)], env, world, None, None)
    target.experiment = policy.metadata.get("experiment")
    if policy.metadata.get("eval"):  # the eval: section of the spec it was trained with
        from navbench.spec import EvalSection

        target.eval_defaults = EvalSection.model_validate(policy.metadata["eval"])
    return target


@dataclass
class World:
    """Where an evaluation plays: the env, its parameters, its ``eval:`` defaults and the
    MLflow experiment its own run (a baseline's, an outside agent's) goes to by default."""

    env_name: str
    env_params: dict[str, Any]
    eval_defaults: Any
    experiment: str = "navbench"


def env_from(source: str, tracking_uri: str | None, out: Path) -> World:
    """The world of ``source``: a spec file (``.yaml``/``.yml``/``.toml``), a policy file or
    trainer checkpoint, or a training run (id, ``latest``, ``latest:<name>``) -- for
    evaluating a baseline or an outside agent there; its experiment is the spec's, the run's
    or the one the policy was trained in (``navbench`` where a file does not say)."""
    from navbench.spec import load_spec

    if Path(source).suffix in (".yaml", ".yml", ".toml"):
        spec = load_spec(source)
        return World(spec.env.name, spec.env.params(), spec.eval, spec.tracking.experiment)
    found = resolve_target(source, tracking_uri, out)
    experiment = found.experiment or "navbench"  # a policy file of navbench 0.2 names none
    return World(found.env_name, found.env_params, found.eval_defaults, experiment)


def prepare_evaluation(
    target: str | None,
    algo: str | None,
    env_from_source: str | None,
    experiment: str | None,
    tracking_uri: str | None,
    out: Path,
    maps: str | None = None,
    **flags: Any,
) -> tuple[EvaluationTarget, list[Any], int]:
    """What ``navbench evaluate`` runs: the target (a run, file, outside agent, or the
    baseline ``algo``), in its world or ``env_from_source``'s, the conditions and episodes per
    condition (``flags`` as :func:`evaluation_plan` takes them), every condition checked as a
    valid env (``maps``: the maps to play instead of the world's, comma-separated); a baseline
    or outside agent gets its MLflow run (in ``experiment``, else the
    world's). Raises ``ValueError`` / ``TrackingError`` / ``SpecError`` before anything runs."""
    resolved, world = resolve_agents(target, algo, env_from_source, tracking_uri, out, maps)
    conds, episodes = evaluation_plan(resolved, **flags)
    try:
        check_conditions(resolved.env_name, resolved.env_params, conds)
    except MapError as error:
        if resolved.kind != "train" or "env." not in str(error):
            raise
        raise type(error)(  # its env settings are its training's, not evaluate's to change
            f"{error} (a trained policy plays with its training's env settings: train one with"
            " them to evaluate on this map)"
        ) from None
    if resolved.tracker is not None and resolved.parent_run_id is not None:
        from navbench.evaluation.map_identity import check_same_maps, played_maps
        from navbench.evaluation.recording import warn_if_replacing

        tags = resolved.tracker.get_run(resolved.parent_run_id).data.tags
        played = played_maps(resolved.env_params, conds)
        check_same_maps(tags, resolved.trained_maps, resolved.env_params, played)
        warn_if_replacing(resolved, conds, episodes)
    if resolved.kind != "train":  # a baseline or an outside agent: a run of its own
        name = experiment or (world.experiment if world else "navbench")
        attach_baseline_run(resolved, tracking_uri, out, name, conds, episodes)
        resolved.experiment = name
    return resolved, conds, episodes


def resolve_agents(
    target: str | None,
    algo: str | None,
    env_from_source: str | None,
    tracking_uri: str | None,
    out: Path,
    maps: str | None = None,
    command: str = "evaluate",
) -> tuple[EvaluationTarget, World | None]:
    """The agents ``navbench evaluate`` (or ``render``: ``command``, whose map option is
    ``--map``) plays: the target or the baseline ``algo``, in its world or
    ``env_from_source``'s (returned too), on ``maps`` where given; ``ValueError`` /
    ``TrackingError`` for what cannot be."""
    if (target is None) == (algo is None):
        raise ValueError(f"{command}: give a training run / policy file, or --algo BASELINE")
    world = env_from(env_from_source, tracking_uri, out) if env_from_source else None
    if algo is not None:
        resolved = baseline_target(algo, *((world.env_name, world.env_params) if world else ()))
    else:
        resolved = resolve_target(str(target), tracking_uri, out)
    if world is not None:
        if resolved.kind == "train":
            raise ValueError("--env-from: a trained agent plays its own world; drop it")
        resolved.env_name, resolved.env_params = world.env_name, dict(world.env_params)
        resolved.eval_defaults = world.eval_defaults
    if resolved.kind == "train":
        resolved.trained_maps = resolved.env_params.get("map")
    if maps is not None:
        option = "--maps" if command == "evaluate" else "--map"
        entry = maps_option(resolved.env_name, maps, option, resolved.env_params.get("map"))
        resolved.env_params = {**resolved.env_params, "map": entry}
    return resolved, world


def maps_option(
    env_name: str, maps: str, option: str = "--maps", own: Any = None
) -> str | tuple[str, ...]:
    """The ``map`` parameter ``option`` (``--maps``) gives (one entry or several), a name the
    tables give one of the world's ``own`` maps (its ``map`` parameter) standing for its
    entry (``east-wing`` for ``buildings/east-wing/map.yaml``); ``ValueError`` naming the
    option for a world without maps or an empty list."""
    from navbench.envs.registration import world_config

    config = world_config(env_name)
    if config is None or "map" not in config.__dataclass_fields__:
        raise ValueError(
            f"{option}: {env_name} has no maps (navbench/IndoorNavMap-v0 has; a policy plays "
            "the world it was trained in, a baseline a map world from --env-from SPEC_OR_RUN)"
        )
    entries = tuple(_own_entry(m.strip(), own) for m in maps.split(",") if m.strip())
    if not entries:
        raise ValueError(
            f"{option}: expected map YAML files or packaged map names, comma-separated"
        )
    return entries[0] if len(entries) == 1 else entries


def _own_entry(entry: str, own: Any) -> str:
    """The entry of the world's ``own`` maps that ``entry`` names by its table name, else
    ``entry`` (a file, a packaged map: as given)."""
    from navbench.envs.mapworld.config import PACKAGED_MAPS
    from navbench.evaluation.conditions import map_entry

    if own is None or entry in PACKAGED_MAPS or entry.endswith((".yaml", ".yml")):
        return entry
    try:
        return map_entry(own, entry)
    except ValueError:  # not one of them: read as a path (and named so if there is none)
        return entry


#: The option that sets each condition keyword, for errors.
_KEYWORD_OPTIONS = {
    "n_obstacles": "--obstacles",
    "action_fault": "--fault",
    "action_fault_prob": "--fault-probs",
    "sensor_noise_std": "--sensor-noise",
}


def check_conditions(
    env_name: str, env_params: dict[str, Any], conds: list[Any], command: str = "evaluate"
) -> None:
    """``ValueError`` (one line, naming the option and what ``command`` should be given
    instead) unless every condition is one the world takes (its declared condition keywords)
    and a valid set of its parameters."""
    from navbench.envs.features import refused_condition_keywords
    from navbench.envs.registration import world_config

    config = world_config(env_name)
    for cond in conds:  # every condition must be a valid env before anything runs
        refused = refused_condition_keywords(env_name, cond.env_params(env_params))
        if refused:
            option = _KEYWORD_OPTIONS[refused[0]]
            zero = option == "--obstacles" and command == "evaluate"
            hint = "--obstacles 0" if zero else f"no {option}"
            raise ValueError(
                f"{option}: {env_name} does not take {refused[0]} (its features declare "
                f"the conditions it takes); {command} it with {hint}"
            )
        if config is not None:
            try:
                config(**cond.env_params(env_params, env_name))
            except ValueError as error:  # a condition's value: named by the option that set it
                key, _, rest = str(error).partition(": ")
                option = _KEYWORD_OPTIONS.get(key)
                raise (ValueError(f"{option} ({key}): {rest}") if option else error) from None


def evaluation_plan(
    target: EvaluationTarget,
    obstacles: str | None = None,
    fault: str | None = None,
    fault_probs: str | None = None,
    sensor_noise: str | None = None,
    episodes: int | None = None,
) -> tuple[list[Any], int]:
    """The conditions and episodes per condition of an evaluation: each option given
    (``navbench evaluate``'s comma-separated strings) or else the training run's ``eval:``
    section, else navbench's defaults (1 000 episodes at 100, 150, 200 obstacles, no faults,
    no noise). ``ValueError`` naming the option when one is bad."""
    from navbench.envs.features import world_features
    from navbench.evaluation.conditions import listed, parse_conditions, with_maps
    from navbench.spec import EvalSection

    plan = target.eval_defaults or EvalSection()
    takes = world_features(target.env_name).conditions
    without_counts = takes is not None and "n_obstacles" not in takes  # a map world
    if obstacles is None and without_counts:
        obstacles = "0"  # a world without cylinder counts has one obstacle setting
    conds = parse_conditions(
        obstacles if obstacles is not None else listed(plan.obstacles),
        fault if fault is not None else plan.fault,
        fault_probs if fault_probs is not None else listed(plan.fault_probs),
        sensor_noise if sensor_noise is not None else listed(plan.sensor_noise),
    )
    maps = target.env_params.get("map")
    if maps is not None and without_counts:
        conds = with_maps(conds, maps)  # a map world: every condition on each of its maps
    return conds, episodes if episodes is not None else plan.episodes


def external_target(target: str) -> EvaluationTarget:
    """A Stable-Baselines3 model file or a ``module:function`` controller, on the default
    environment (see :mod:`navbench.evaluation.outside`)."""
    from navbench.evaluation.conditions import Agent
    from navbench.evaluation.outside import load_callable, load_sb3

    if target.endswith(".zip"):
        model = load_sb3(Path(target))
        label, source = f"sb3-{model.algo}", str(Path(target).resolve())
        controller: Any = model
    else:
        controller, label, source = load_callable(target), target, target
    agent = Agent(label, None, controller)
    return EvaluationTarget(
        [agent], {}, "navbench/IndoorNav-v0", None, None, kind="external", source=source
    )


def baseline_target(
    algo: str, env_name: str = "navbench/IndoorNav-v0", env_params: dict[str, Any] | None = None
) -> EvaluationTarget:
    """A registered non-learning controller on the world ``env_name`` with ``env_params``
    (default: the paper's room), built for that world's parameters."""
    from navbench.agents import ALGOS
    from navbench.envs.features import world_env_config, world_features
    from navbench.evaluation.conditions import Agent

    if algo not in ALGOS:
        raise ValueError(f"--algo: unknown algorithm {algo!r}; known: {', '.join(ALGOS.names())}")
    spec = ALGOS.get(algo)
    if spec.make_controller is None:
        raise ValueError(
            f"--algo: {algo} learns; train it (navbench train --algo {algo}) and evaluate the run"
        )
    if algo == "oracle" and not world_features(env_name).static_map:
        raise ValueError(
            f"--algo: the oracle plans on a static map; not applicable to {env_name}, which "
            "declares none (its obstacles move, or it does not say WorldFeatures(static_map=True))"
        )
    params = dict(env_params or {})
    # the conditions change counts, faults and noise only, never what the controller reads
    takes = world_features(env_name).conditions
    empty = {"n_obstacles": 0} if takes is None or "n_obstacles" in takes else {}
    controller = spec.make_controller(world_env_config(env_name, {**params, **empty}))
    agents = [Agent(algo, None, controller)]
    return EvaluationTarget(agents, params, env_name, None, None, kind="baseline")


def attach_baseline_run(
    target: EvaluationTarget,
    tracking_uri: str | None,
    out: Path,
    experiment_name: str,
    conds: list[Any],
    episodes: int,
) -> None:
    """Create the MLflow run that records the evaluation of a baseline or an external agent
    (its kind: ``baseline`` or ``external``, with ``navbench.source`` for the latter)."""
    from dataclasses import replace

    from navbench import __version__

    tracker = Tracker.connect(tracking_uri, out)
    experiment = tracker.experiment_id(experiment_name)
    algo = target.agents[0].algo
    tags = {
        KIND_TAG: target.kind,
        "algo": algo,
        "navbench.version": __version__,
        "navbench.git_commit": git_commit(),
    }
    if target.source:
        tags[SOURCE_TAG] = target.source
    params = {"algo": algo, "episodes": str(episodes), "conditions": ";".join(c.key for c in conds)}
    run_id = tracker.start_run(experiment, f"{algo}-evaluate", tags, params)
    target.agents[:] = [replace(a, run_id=run_id) for a in target.agents]
    target.parent_run_id = run_id
    target.tracker = tracker
    target.own_run = True
