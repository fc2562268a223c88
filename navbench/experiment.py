"""``navbench train`` as a library call: a RunSpec trained as one population, tracked in MLflow.

One MLflow parent run per invocation (the resolved spec as ``spec.yaml``, the checkpoint and
the policies as artifacts) and one child run per seed (per-episode metrics, periodic
validation success rate, its policy). Checkpoints are written atomically to
``<out>/checkpoints/<parent run id>/trainer.pt`` every ``train.checkpoint_every`` vector-env
steps, at the end and when stopped, and copied into the parent run's artifacts. Resuming
continues from that checkpoint with exactly the numbers of an uninterrupted run, and never logs
a metric step twice.
"""

from __future__ import annotations

import tempfile
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

from navbench.atomic import atomic_write_bytes
from navbench.spec import RunSpec, SpecError, build_spec
from navbench.tracking import KIND_TAG, MetricBuffer, Tracker, TrackingError, git_commit

CHECKPOINT_NAME = "trainer.pt"
RECENT = 100  # episodes behind the "recent" success rate and return


class TrainObserver(Protocol):
    """What a front end (the CLI's progress display) hears about a training run."""

    def started(self, spec: RunSpec, parent_id: str, episodes_done: list[int]) -> None: ...

    def progressed(
        self, agent: int, episodes: int, success: float, ret: float, sps: float
    ) -> None: ...

    def validated(self, agent: int, episode: int, success_rate: float) -> None: ...

    def checkpointed(self, path: Path) -> None: ...


class _Silent:
    def started(self, spec: RunSpec, parent_id: str, episodes_done: list[int]) -> None:
        pass

    def progressed(self, agent: int, episodes: int, success: float, ret: float, sps: float) -> None:
        pass

    def validated(self, agent: int, episode: int, success_rate: float) -> None:
        pass

    def checkpointed(self, path: Path) -> None:
        pass


@dataclass
class TrainOutcome:
    """What a training invocation left behind."""

    parent_run_id: str
    child_run_ids: dict[int, str]
    finished: bool
    checkpoint: Path
    policies: dict[int, Path] = field(default_factory=dict)
    artifact_uri: str = ""
    tracking_uri: str = ""
    episodes: list[int] = field(default_factory=list)


def run_dir(spec: RunSpec, parent_id: str) -> Path:
    """The local folder of a run's checkpoints and policies."""
    return spec.tracking.out / "checkpoints" / parent_id


def validation_env(spec: RunSpec) -> dict[str, Any]:
    """Env parameters of the validation scenarios: the training ones."""
    return spec.env.params()


def check_trainable(spec: RunSpec) -> None:
    """Raise :class:`SpecError` if ``spec``'s algorithm cannot be trained."""
    from navbench.algos import ALGOS

    if not ALGOS.get(spec.algo.name).learning:
        raise SpecError(
            [
                f"algo.name: {spec.algo.name} is a baseline and does not train; "
                f"evaluate it with: navbench evaluate --algo {spec.algo.name}"
            ]
        )


def train(
    spec: RunSpec,
    observer: TrainObserver | None = None,
    should_stop: Callable[[], bool] | None = None,
    tracker: Tracker | None = None,
    parent_run_id: str | None = None,
    extra_tags: dict[str, str] | None = None,
) -> TrainOutcome:
    """Train ``spec`` from scratch (see the module docstring); returns the outcome.

    Raises :class:`SpecError` / :class:`TrackingError` before creating anything when the spec
    cannot be trained or the tracking store cannot be reached. ``parent_run_id`` nests the
    training run under another run (a sweep's study run); ``extra_tags`` are added to it.
    """
    check_trainable(spec)
    tracker = tracker or Tracker.connect(spec.tracking.tracking_uri, spec.tracking.out)
    from navbench import __version__
    from navbench.train import PopulationTrainer, configure_torch_threads

    experiment = tracker.experiment_id(spec.tracking.experiment)
    commit = git_commit()
    base_tags = {
        KIND_TAG: "train",
        "navbench.version": __version__,
        "navbench.git_commit": commit,
        "algo": spec.algo.name,
    }
    params = spec.flat()
    parent = tracker.start_run(
        experiment,
        spec.tracking.run_name or f"{spec.algo.name}-train",
        {**base_tags, **(extra_tags or {})},
        params,
        parent=parent_run_id,
    )
    tracker.log_text(parent, spec.to_yaml(), "spec.yaml")
    children = {}
    for agent, seed in enumerate(spec.train.seeds):
        tags = {**base_tags, KIND_TAG: "seed", "seed": str(seed), "agent": str(agent)}
        children[agent] = tracker.start_run(
            experiment,
            f"{spec.algo.name}-seed{seed}",
            tags,
            {**params, "seed": str(seed)},
            parent=parent,
        )
    configure_torch_threads(len(spec.train.seeds), spec.train.threads)
    config = spec.algo.agent_config()
    trainer = PopulationTrainer(
        [config] * len(spec.train.seeds),
        spec.train.seeds,
        spec.env.params(),
        spec.train.robots_per_agent,
        env_name=spec.env.name,
        algo=spec.algo.name,
    )
    return _loop(spec, tracker, parent, children, trainer, observer or _Silent(), should_stop)


@dataclass
class Resumable:
    """A stopped training run, checked and loaded, ready to continue."""

    spec: RunSpec
    tracker: Tracker
    parent_run_id: str
    children: dict[int, str]
    trainer: Any


def open_resume(run_id: str, tracking_uri: str | None, out: Path) -> Resumable:
    """Check that ``run_id`` is a stopped training run with a checkpoint and load it; raises
    :class:`TrackingError` (unknown run, finished run, no checkpoint) before changing anything."""
    tracker = Tracker.connect(tracking_uri, out, create=False)
    run = tracker.get_run(run_id)
    if run.data.tags.get(KIND_TAG) != "train":
        raise TrackingError(f"--resume: run {run_id} is not a navbench training run")
    if run.info.status == "FINISHED":
        raise TrackingError(f"--resume: run {run_id} already finished; nothing to resume")
    with tempfile.TemporaryDirectory() as tmp:
        text = tracker.download(run_id, "spec.yaml", Path(tmp)).read_text()
    import yaml

    spec = build_spec(yaml.safe_load(text))
    spec = spec.model_copy(update={"tracking": spec.tracking.model_copy(update={"out": out})})
    from navbench.train import PopulationTrainer, configure_torch_threads

    local = run_dir(spec, run_id) / CHECKPOINT_NAME
    if not local.exists():  # another machine's run: fetch the checkpoint from the store
        with tempfile.TemporaryDirectory() as tmp:
            try:
                fetched = tracker.download(run_id, f"checkpoints/{CHECKPOINT_NAME}", Path(tmp))
            except Exception:
                raise TrackingError(f"--resume: run {run_id} has no checkpoint yet") from None
            atomic_write_bytes(local, fetched.read_bytes())
    configure_torch_threads(len(spec.train.seeds), spec.train.threads)
    trainer = PopulationTrainer.from_checkpoint(local)
    children = {
        int(child.data.tags["agent"]): child.info.run_id
        for child in tracker.children(run_id, run.info.experiment_id)
    }
    return Resumable(spec, tracker, run_id, children, trainer)


def resume(
    run: Resumable,
    observer: TrainObserver | None = None,
    should_stop: Callable[[], bool] | None = None,
) -> TrainOutcome:
    """Continue a run opened with :func:`open_resume` (same numbers as never stopping)."""
    for run_id in [run.parent_run_id, *run.children.values()]:
        run.tracker.set_status(run_id, "RUNNING")
    return _loop(
        run.spec,
        run.tracker,
        run.parent_run_id,
        run.children,
        run.trainer,
        observer or _Silent(),
        should_stop,
    )


def _loop(
    spec: RunSpec,
    tracker: Tracker,
    parent: str,
    children: dict[int, str],
    trainer: Any,
    observer: TrainObserver,
    should_stop: Callable[[], bool] | None,
) -> TrainOutcome:
    from navbench.algos.seeding import VALIDATION_SEED_BASE
    from navbench.evaluate import evaluation_seeds, run_episodes, success_rate

    folder = run_dir(spec, parent)
    checkpoint = folder / CHECKPOINT_NAME
    buffer = MetricBuffer(tracker)
    # steps already in MLflow (a resumed run logged some after its last checkpoint)
    logged = {a: tracker.last_step(r, "episode_return") for a, r in children.items()}
    validated = {a: tracker.last_step(r, "val_success_rate") for a, r in children.items()}
    recent = {a: deque(maxlen=RECENT) for a in children}
    returns = {a: deque(maxlen=RECENT) for a in children}
    seeds = evaluation_seeds(spec.train.validation_episodes, VALIDATION_SEED_BASE)
    every = spec.train.validate_every
    total = spec.train.episodes
    last_save = trainer.progress.vector_steps
    clock = [time.perf_counter(), trainer.progress.vector_steps]
    observer.started(spec, parent, list(trainer.progress.episodes))

    def validate(agent: int, episode: int) -> None:
        if episode <= validated[agent]:
            return
        rate = success_rate(
            run_episodes(trainer.policy(agent), seeds, validation_env(spec), spec.env.name)
        )
        buffer.add(children[agent], [("val_success_rate", rate, episode)])
        validated[agent] = episode
        observer.validated(agent, episode, rate)

    def save() -> None:
        buffer.flush()
        trainer.save(checkpoint)
        tracker.log_artifact(parent, checkpoint, "checkpoints")
        observer.checkpointed(checkpoint)

    def on_records(records: list[Any]) -> None:
        nonlocal last_save
        now = time.perf_counter()
        steps = trainer.progress.vector_steps
        sps = (steps - clock[1]) * trainer.robots_per_agent / max(now - clock[0], 1e-9)
        clock[0], clock[1] = now, steps
        for r in records:
            a = r.agent
            recent[a].append(r.success)
            returns[a].append(r.episode_return)
            if r.episode > logged[a]:
                rows = [
                    ("episode_return", r.episode_return, r.episode),
                    ("episode_length", r.length, r.episode),
                    ("success", float(r.success), r.episode),
                    ("collision", float(r.collision), r.episode),
                    ("timeout", float(r.timeout), r.episode),
                    ("env_steps", r.env_steps, r.episode),
                    ("steps_per_second", sps, r.episode),
                ]
                rows += [(f"reward_{k}", v, r.episode) for k, v in r.reward_terms.items()]
                buffer.add(children[a], rows)
                logged[a] = r.episode
            if every and r.episode % every == 0:
                validate(a, r.episode)
            observer.progressed(
                a,
                r.episode,
                sum(recent[a]) / len(recent[a]),
                sum(returns[a]) / len(returns[a]),
                sps,
            )
        if trainer.progress.vector_steps - last_save >= spec.train.checkpoint_every:
            save()
            last_save = trainer.progress.vector_steps

    try:
        finished = trainer.run(total, callback=on_records, should_stop=should_stop)
    except BaseException:
        # interrupted mid-step: the state is not consistent, keep the last checkpoint
        buffer.flush()
        for run_id in [*children.values(), parent]:
            tracker.set_status(run_id, "KILLED")
        raise
    if finished:
        for agent in children:
            validate(agent, total)
    save()
    policies = {}
    if finished:
        for agent, child in children.items():
            seed = trainer.seeds[agent]
            path = trainer.policy(agent).save(
                folder / "policies" / f"{spec.algo.name}_seed{seed}.pt"
            )
            policies[agent] = path
            tracker.log_artifact(child, path, "policy")
            tracker.log_artifact(parent, path, "policies")
    buffer.flush()
    status = "FINISHED" if finished else "KILLED"
    for run_id in [*children.values(), parent]:
        tracker.set_status(run_id, status)
    run = tracker.get_run(parent)
    return TrainOutcome(
        parent_run_id=parent,
        child_run_ids=dict(children),
        finished=finished,
        checkpoint=checkpoint,
        policies=policies,
        artifact_uri=run.info.artifact_uri,
        tracking_uri=tracker.uri,
        episodes=[min(e, total) for e in trainer.progress.episodes],
    )


# ------------------------------------------------------------------------------ evaluation
@dataclass
class EvaluationTarget:
    """What ``navbench evaluate TARGET`` resolved to."""

    agents: list[Any]
    env_params: dict[str, Any]
    env_name: str
    parent_run_id: str | None
    tracker: Tracker | None


def resolve_target(target: str, tracking_uri: str | None, out: Path) -> EvaluationTarget:
    """A policy file, a trainer checkpoint (all its agents), an MLflow training run id (parent:
    every seed; child: that seed), ``latest`` (the newest finished training run) or
    ``latest:<run name>`` (the newest finished training run of that name). Raises
    :class:`TrackingError` if it is none."""
    from navbench.evaluate import Agent
    from navbench.policy import load_policy

    path = Path(target)
    if path.is_file():
        from navbench.checkpoint import load_checkpoint
        from navbench.train import CHECKPOINT_FORMAT

        state = load_checkpoint(path)
        if state.get("format") == CHECKPOINT_FORMAT:
            env = {
                k: tuple(v) if isinstance(v, list) else v for k, v in state["env_params"].items()
            }
            agents = [
                Agent(state["algo"], seed, load_policy(path, agent=i))
                for i, seed in enumerate(state["seeds"])
            ]
            return EvaluationTarget(agents, env, state.get("env_name", "IndoorNav-v0"), None, None)
        policy = load_policy(path)
        seed = policy.metadata.get("seed")
        return EvaluationTarget([Agent(policy.algo, seed, policy)], {}, "IndoorNav-v0", None, None)
    if path.suffix in (".pt", ".pth") or "/" in target:
        raise TrackingError(f"RUN_ID_OR_CHECKPOINT: no file {target}")
    tracker = Tracker.connect(tracking_uri, out, create=False)
    if target == "latest":
        target = latest_training_run(tracker)
    elif target.startswith("latest:"):
        target = latest_training_run(tracker, target.removeprefix("latest:"))
    run = tracker.get_run(target)
    kind = run.data.tags.get(KIND_TAG)
    if kind == "seed":
        parent_id = run.data.tags["mlflow.parentRunId"]
        runs = [run]
    elif kind == "train":
        parent_id = target
        runs = sorted(
            tracker.children(target, run.info.experiment_id),
            key=lambda r: int(r.data.tags["agent"]),
        )
    else:
        raise TrackingError(f"RUN_ID_OR_CHECKPOINT: run {target} is not a navbench training run")
    with tempfile.TemporaryDirectory() as tmp:
        spec_text = tracker.download(parent_id, "spec.yaml", Path(tmp)).read_text()
        import yaml

        spec = build_spec(yaml.safe_load(spec_text))
        agents = []
        for child in runs:
            seed = int(child.data.tags["seed"])
            name = f"policy/{spec.algo.name}_seed{seed}.pt"
            try:
                file = tracker.download(child.info.run_id, name, Path(tmp) / child.info.run_id)
            except Exception:
                raise TrackingError(
                    f"RUN_ID_OR_CHECKPOINT: run {child.info.run_id} has no trained policy yet "
                    "(unfinished? resume it with navbench train --resume)"
                ) from None
            agents.append(Agent(spec.algo.name, seed, load_policy(file), child.info.run_id))
    return EvaluationTarget(agents, spec.env.params(), spec.env.name, parent_id, tracker)


def baseline_target(algo: str) -> EvaluationTarget:
    """A registered non-learning controller on the default environment."""
    from navbench.algos import ALGOS
    from navbench.envs.config import IndoorNavConfig
    from navbench.evaluate import Agent

    if algo not in ALGOS:
        raise ValueError(f"--algo: unknown algorithm {algo!r}; known: {', '.join(ALGOS.names())}")
    spec = ALGOS.get(algo)
    if spec.make_controller is None:
        raise ValueError(
            f"--algo: {algo} learns; train it (navbench train --algo {algo}) and evaluate the run"
        )
    # the conditions change counts, faults and noise only, never what the controller reads
    controller = spec.make_controller(IndoorNavConfig())
    return EvaluationTarget([Agent(algo, None, controller)], {}, "IndoorNav-v0", None, None)


def attach_baseline_run(
    target: EvaluationTarget,
    tracking_uri: str | None,
    out: Path,
    experiment_name: str,
    conds: list[Any],
    episodes: int,
) -> None:
    """Create the MLflow run that records a baseline's evaluation (kind ``baseline``)."""
    from dataclasses import replace

    from navbench import __version__

    tracker = Tracker.connect(tracking_uri, out)
    experiment = tracker.experiment_id(experiment_name)
    algo = target.agents[0].algo
    tags = {
        KIND_TAG: "baseline",
        "algo": algo,
        "navbench.version": __version__,
        "navbench.git_commit": git_commit(),
    }
    params = {"algo": algo, "episodes": str(episodes), "conditions": ";".join(c.key for c in conds)}
    run_id = tracker.start_run(experiment, f"{algo}-evaluate", tags, params)
    target.agents[:] = [replace(a, run_id=run_id) for a in target.agents]
    target.parent_run_id = run_id
    target.tracker = tracker


def latest_training_run(tracker: Tracker, run_name: str | None = None) -> str:
    """The id of the most recently started finished training run in the store (of that
    ``run_name`` if given)."""
    experiments = [e.experiment_id for e in tracker.client.search_experiments()]
    query = f"tags.`{KIND_TAG}` = 'train' and attributes.status = 'FINISHED'"
    if run_name is not None:
        if "'" in run_name:
            raise TrackingError(f"RUN_ID_OR_CHECKPOINT: a run name with a quote: {run_name}")
        query += f" and attributes.run_name = '{run_name}'"
    runs = tracker.client.search_runs(
        experiments, filter_string=query, order_by=["attributes.start_time DESC"], max_results=1
    )
    if not runs:
        which = "training run" if run_name is None else f"training run named {run_name!r}"
        raise TrackingError(f"RUN_ID_OR_CHECKPOINT: no finished {which} in the store yet")
    return runs[0].info.run_id


def log_evaluation(
    target: EvaluationTarget,
    summary_rows: list[dict[str, Any]],
    files: list[Path],
) -> None:
    """Log evaluation metrics to each seed's run (``eval/<condition>/<statistic>``) and the
    CSV files to the parent run (``evaluation/<UTC time>/``)."""
    if target.tracker is None or target.parent_run_id is None:
        return
    from navbench.evaluate import Condition

    stats = (
        "spl",
        "solvable_rate",
        "success_rate",
        "success_low",
        "success_high",
        "collision_rate",
        "timeout_rate",
        "mean_time_s",
        "mean_path_length_m",
        "min_clearance_m",
        "episodes",
    )
    for row in summary_rows:
        if row["run_id"] is None:
            continue
        cond = Condition(row["obstacles"], row["fault"], row["fault_prob"], row["sensor_noise"])
        metrics = [
            (f"eval/{cond.key}/{name}", float(row[name]), 0)
            for name in stats
            if row[name] == row[name]  # skip NaN (no successful episode)
        ]
        target.tracker.log_metrics(row["run_id"], metrics)
    label = time.strftime("evaluation/%Y%m%dT%H%M%SZ", time.gmtime())
    for file in files:
        target.tracker.log_artifact(target.parent_run_id, file, label)
