"""``navbench train`` as a library call: a RunSpec trained as one population, tracked in MLflow.

One MLflow parent run per invocation (tags: algo, ``navbench.variant`` such as ``dl-td3``, the
replay noise, git commit, version; the resolved spec as ``spec.yaml``, the checkpoint and the
policies as artifacts) and one child run per seed (per-episode metrics, periodic validation
success rate, its policy). Checkpoints are written atomically to
``<out>/checkpoints/<parent run id>/trainer.pt`` (see
:mod:`navbench.training.tracked_loop`). Resuming continues from that checkpoint with exactly
the numbers of an uninterrupted run, and never logs a metric step twice.
"""

from __future__ import annotations

import contextlib
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

from navbench.agents.registry import NOISE_FIELD, NOISE_KIND_TAG, noise_kind
from navbench.atomic import atomic_write_bytes
from navbench.envs.mapworld.launch_folder import LAUNCH_DIR_TAG, launch_folder, search_also
from navbench.envs.mapworld.names import fingerprint_tags
from navbench.envs.mapworld.occupancy import MapError
from navbench.spec import RunSpec, SpecError, build_spec
from navbench.tracking import (
    CHECKPOINTED_TAG,
    GROUP_TAG,
    KIND_TAG,
    VARIANT_TAG,
    Tracker,
    TrackingError,
    git_commit,
)
from navbench.training.stored_runs import (  # noqa: F401 (their home before navbench 0.3)
    TRIAL_TAG,
    can_resume,
    children_by_agent,
    has_checkpoint,
    latest_training_run,
    resolve_latest,
)
from navbench.training.tracked_loop import CHECKPOINT_NAME, TrackedLoop, TrainOutcome, run_dir


class TrainObserver(Protocol):
    """What a front end (the CLI's progress display) hears about a training run. An observer
    may also have ``learning_started(agent, episode)``, called once per agent at the first
    episode it finishes with learning under way (after ``algo.learning_starts``
    transitions), or at the start of a resumed run that learns already (``episode``: its
    episodes so far)."""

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


def check_trainable(spec: RunSpec) -> None:
    """Raise :class:`SpecError` if ``spec``'s algorithm cannot be trained, its environment
    does not meet navbench's contract (:mod:`navbench.envs.contract`), or its learner does not
    meet the population contract (:mod:`navbench.agents.contract`)."""
    from navbench.envs.contract import EnvContractError, check_env_contract

    check_learns(spec)
    try:
        check_env_contract(spec.env.name, spec.env.params())
    except EnvContractError as error:
        raise SpecError([str(error)]) from None
    check_learner(spec)


def check_learns(spec: RunSpec) -> None:
    """Raise :class:`SpecError` (one line) if ``spec``'s algorithm is a baseline (it trains
    nothing), its device is not on this machine, or its ``eval:`` conditions are ones
    ``navbench evaluate`` could not run (said before the training, not by the evaluation
    after it; a stored spec is not held to it: an old run still resumes): the part of
    :func:`check_trainable` that takes no time (a sweep checks it for every grid value)."""
    from navbench.agents import ALGOS
    from navbench.spec.algo import evaluate_baseline_hint
    from navbench.spec.conditions import check_condition_values

    names = {name: f"eval.{name}" for name in ("fault", "fault_probs", "sensor_noise")}
    plan = spec.eval
    try:
        check_condition_values(plan.fault, plan.fault_probs, plan.sensor_noise, names)
    except ValueError as error:
        raise SpecError([str(error)]) from None

    if not ALGOS.get(spec.algo.name).learning:
        raise SpecError(
            [
                f"algo.name: {spec.algo.name} is a baseline and does not train; "
                + evaluate_baseline_hint(spec.algo.name)
            ]
        )
    check_device(spec.train.device)


def check_learner(spec: RunSpec) -> None:
    """Raise :class:`SpecError` (one line) unless the spec's algorithm builds a population
    that meets navbench's population contract (:mod:`navbench.agents.contract`) on the
    observation and action sizes of the spec's world."""
    from navbench.agents.contract import PopulationContractError, check_population
    from navbench.envs import make

    env = make(spec.env.name, num_envs=1, **spec.env.params())
    obs_dim = int(env.single_observation_space.shape[0])
    act_dim = int(env.single_action_space.shape[0])
    env.close()
    try:
        check_population(spec.algo.name, spec.algo.agent_config(), obs_dim, act_dim)
    except PopulationContractError as error:
        raise SpecError([str(error)]) from None


def check_device(device: str) -> None:
    """Raise :class:`SpecError` if torch cannot use ``device`` on this machine."""
    if not device.startswith("cuda"):
        return
    import torch

    if not torch.cuda.is_available():
        raise SpecError(
            [f"train.device: {device} is not available here (torch sees no CUDA GPU); use cpu"]
        )
    index = int(device.partition(":")[2] or 0)
    if index >= torch.cuda.device_count():
        count = torch.cuda.device_count()
        raise SpecError([f"train.device: {device} does not exist (this machine has {count})"])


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
    from navbench.training.threads import configure_torch_threads

    experiment = tracker.experiment_id(spec.tracking.experiment)
    variant = spec.algo.variant()
    base_tags = training_tags(spec)
    params = spec.flat()
    parent = tracker.start_run(
        experiment,
        training_run_name(spec),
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
            f"{variant}-seed{seed}",
            tags,
            {**params, "seed": str(seed)},
            parent=parent,
        )
    configure_torch_threads(len(spec.train.seeds), spec.train.threads)
    trainer = new_trainer(spec)
    loop = TrackedLoop(spec, tracker, parent, children, trainer, observer or _Silent())
    return loop.run(should_stop)


def training_run_name(spec: RunSpec) -> str:
    """The name of ``spec``'s training run in MLflow (what ``latest:NAME`` takes): its
    ``tracking.run_name`` (``{variant}`` replaced) or ``<variant>-train``."""
    return (spec.tracking.run_name or "{variant}-train").replace("{variant}", spec.algo.variant())


def training_tags(spec: RunSpec) -> dict[str, str]:
    """The tags of a training run and its seeds' runs: kind, versions, algorithm and variant,
    replay noise, group, and the launch folder where a map entry is relative."""
    from navbench import __version__

    config = spec.algo.agent_config()
    tags = {
        KIND_TAG: "train",
        "navbench.version": __version__,
        "navbench.git_commit": git_commit(),
        "algo": spec.algo.name,
        VARIANT_TAG: spec.algo.variant(),
    }
    if hasattr(config, NOISE_FIELD):
        tags[NOISE_FIELD] = f"{getattr(config, NOISE_FIELD):g}"
        kind = noise_kind(config)
        if kind and getattr(config, NOISE_FIELD) > 0:  # what the noise perturbs, if not all
            tags[NOISE_KIND_TAG] = kind
    if spec.tracking.group:
        tags[GROUP_TAG] = spec.tracking.group
    params = spec.env.params()
    launch_dir = launch_folder(params)
    if launch_dir is not None:  # a relative map entry: found from there by a later load
        tags[LAUNCH_DIR_TAG] = launch_dir
    maps = params.get("map")
    if maps:  # which map each name stands for (evaluate refuses another file of the name)
        with contextlib.suppress(MapError):  # the world says so, once it is made
            tags |= fingerprint_tags(maps)
    return tags


def new_trainer(spec: RunSpec) -> Any:
    """A :class:`~navbench.training.trainer.PopulationTrainer` of ``spec`` at its start."""
    from navbench.training.trainer import PopulationTrainer

    trainer = PopulationTrainer(
        [spec.algo.agent_config()] * len(spec.train.seeds),
        spec.train.seeds,
        spec.env.params(),
        spec.train.robots_per_agent,
        env_name=spec.env.name,
        algo=spec.algo.name,
        device=spec.train.device,
    )
    return choose_threads(trainer, spec)


def choose_threads(trainer: Any, spec: RunSpec) -> Any:
    """``trainer``, timing its steps to choose torch's threads
    (:class:`~navbench.training.threads.ThreadChoice`) unless ``spec.train.threads`` fixes them
    or it learns off the CPU (a GPU's steps are asynchronous: their wall time is not theirs)."""
    from navbench.training.threads import ThreadChoice

    if spec.train.threads is None and spec.train.device == "cpu":
        trainer.thread_choice = ThreadChoice()
    return trainer


def _on_device(spec: RunSpec, device: str) -> RunSpec:
    """``spec`` with ``train.device`` set to ``device``; :class:`TrackingError` for a name that
    is not a device."""
    from pydantic import ValidationError

    try:
        train = spec.train.model_validate({**spec.train.model_dump(), "device": device})
    except ValidationError as error:
        message = error.errors()[0]["msg"].removeprefix("Value error, ")
        raise TrackingError(f"--resume: --device: {message}") from None
    return spec.model_copy(update={"train": train})


@dataclass
class Resumable:
    """A stopped training run, checked and loaded, ready to continue."""

    spec: RunSpec
    tracker: Tracker
    parent_run_id: str
    children: dict[int, str]
    trainer: Any
    restarted: bool = False  # stopped before its first checkpoint: trains again from the start


def open_resume(
    run_id: str, tracking_uri: str | None, out: Path, device: str | None = None
) -> Resumable:
    """Check that ``run_id`` is a stopped training run and load its checkpoint (on ``device``,
    default the run's ``train.device``), or, for a run stopped before its first checkpoint, a
    trainer at its start (``restarted``: it trains again from the beginning under the same
    runs, logging only the episodes MLflow does not hold yet); ``latest``
    (``latest:<run name>``) is the newest one that can be resumed (:func:`resolve_latest`).
    Raises :class:`TrackingError` (unknown run, finished run, no such device) before changing
    anything."""
    tracker = Tracker.connect(tracking_uri, out, create=False)
    run_id = resolve_latest(tracker, run_id, resumable=True, out=out)
    run = tracker.get_run(run_id)
    if run.data.tags.get(KIND_TAG) != "train":
        raise TrackingError(f"--resume: run {run_id} is not a navbench training run")
    if run.info.status == "FINISHED":
        raise TrackingError(f"--resume: run {run_id} already finished; nothing to resume")
    with tempfile.TemporaryDirectory() as tmp:
        text = tracker.download(run_id, "spec.yaml", Path(tmp)).read_text()
    import yaml

    search_also(run.data.tags.get(LAUNCH_DIR_TAG))  # a relative map entry: found from there
    spec = build_spec(yaml.safe_load(text))
    # the store it was opened with (spec.yaml holds the URI with its password masked)
    spec = spec.with_tracking(out=out, tracking_uri=tracking_uri)
    from navbench.training.threads import configure_torch_threads
    from navbench.training.trainer import PopulationTrainer

    local = run_dir(spec, run_id) / CHECKPOINT_NAME
    restarted = not local.exists() and not _fetch_checkpoint(tracker, run_id, local)
    configure_torch_threads(len(spec.train.seeds), spec.train.threads)
    if device is not None:  # a checkpoint holds CPU tensors: it continues on any device
        spec = _on_device(spec, device)
    try:
        check_device(spec.train.device)
    except SpecError as error:
        raise TrackingError(f"--resume: {error.lines[0]}") from None
    children = children_by_agent(tracker, run_id, run.info.experiment_id)
    if restarted:  # nothing was lost but time: the same numbers, under the same runs
        _check_restart(run, spec, len(children), out)
        trainer = new_trainer(spec)
    else:
        trainer = choose_threads(PopulationTrainer.from_checkpoint(local, spec.train.device), spec)
    return Resumable(spec, tracker, run_id, children, trainer, restarted)


def _check_restart(run: Any, spec: RunSpec, children: int, out: Path) -> None:
    """:class:`TrackingError` unless a run without a checkpoint in reach can be trained again
    from the start: its first checkpoint never reached the store (:data:`CHECKPOINTED_TAG`) and
    every seed's run was made."""
    run_id = run.info.run_id
    if CHECKPOINTED_TAG in run.data.tags:
        raise TrackingError(
            f"--resume: run {run_id}'s checkpoint is neither under {out} nor in the store (it "
            "was saved where the run trained: resume it there, or give --runs that folder)"
        )
    if children != len(spec.train.seeds):
        raise TrackingError(
            f"--resume: run {run_id} stopped while it was being created (no checkpoint, "
            f"{children} of {len(spec.train.seeds)} seed runs); train it again"
        )


def _fetch_checkpoint(tracker: Tracker, run_id: str, local: Path) -> bool:
    """Copy run ``run_id``'s checkpoint from the store (another machine's run) to ``local``;
    False when the store holds none (the run stopped before its first)."""
    names = {Path(a.path).name for a in tracker.list_artifacts(run_id, "checkpoints")}
    if CHECKPOINT_NAME not in names:
        return False
    with tempfile.TemporaryDirectory() as tmp:
        fetched = tracker.download(run_id, f"checkpoints/{CHECKPOINT_NAME}", Path(tmp))
        atomic_write_bytes(local, fetched.read_bytes())
    return True


def resume(
    run: Resumable,
    observer: TrainObserver | None = None,
    should_stop: Callable[[], bool] | None = None,
) -> TrainOutcome:
    """Continue a run opened with :func:`open_resume` (same numbers as never stopping)."""
    for run_id in [run.parent_run_id, *run.children.values()]:
        run.tracker.set_status(run_id, "RUNNING")
    run.tracker.set_tag(run.parent_run_id, "navbench.device", run.spec.train.device)
    loop = TrackedLoop(
        run.spec, run.tracker, run.parent_run_id, run.children, run.trainer, observer or _Silent()
    )
    return loop.run(should_stop)
