"""The training loop of a tracked run: metrics to MLflow, validation, checkpoints, policies.

Each seed's child run gets per-episode metrics (batched), ``val_success_rate`` every
``train.validate_every`` episodes on fixed validation scenarios, and its policy at the end;
the parent run gets the checkpoint (written atomically every ``train.checkpoint_every``
vector-env steps, at the end and when stopped) and every policy. A resumed run logs no metric
step twice: it starts from the last step MLflow already holds.

While the training runs, metrics are written by a process of their own where the training
may use two cores or more (see :mod:`~navbench.training.metric_buffer`). A tracking server
that goes away does not stop training: metrics wait in a
:class:`~navbench.training.metric_buffer.MetricBuffer`, each checkpoint is written locally with
the unsent rows beside it (``unsent_metrics.json``) and copied to the run when the server is
back. After ``tracking.max_outage_s`` seconds without an answer the run stops with its
checkpoint and :class:`TrackingOutageError`; ``navbench train --resume`` sends the spooled rows
first and continues.
"""

from __future__ import annotations

import os
import time
import warnings
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from navbench.profiling import phase
from navbench.redaction import mask_uri
from navbench.spec import DEFAULT_RUNS_DIR, RunSpec
from navbench.tracking import (
    CHECKPOINTED_TAG,
    Tracker,
    TrackingError,
    default_tracking_uri,
    is_unreachable,
)
from navbench.training.metric_buffer import MetricBuffer
from navbench.training.threads import usable_cores

CHECKPOINT_NAME = "trainer.pt"
#: The metrics a checkpoint's run had not sent when it was written (a tracking outage).
UNSENT_NAME = "unsent_metrics.json"
#: Seconds between two looks at a tracking server that is away, when nothing else is left.
WAIT_S = 5.0
#: Seconds between two timed flushes of the metrics (through the writer process).
FLUSH_EVERY_S = 5.0
#: ``NAVBENCH_METRIC_WRITER=0`` writes the metrics in the training's own process (a sweep's
#: workers do, where they are as many as the cores: a writer would take a busy core).
WRITER_ENV = "NAVBENCH_METRIC_WRITER"


def metric_writer_wanted() -> bool:
    """Whether a training's metrics go through a writer process: where the training may use
    two cores or more (on one the writer would take the loop's), unless :data:`WRITER_ENV`
    is ``0``."""
    return usable_cores() > 1 and os.environ.get(WRITER_ENV, "1") != "0"


def core_spare() -> bool:
    """Whether torch's threads leave a core free for the writer process: where they take
    every core, a flush is in-process (on 2 cores the writer slowed the two-thread phases of
    a paper-setup run by about 4 %, more than it saved)."""
    import torch

    return torch.get_num_threads() < usable_cores()


def store_flags(checkpoint: Path, tracking_uri: str) -> str:
    """The options a command needs to find a run's store again (`` --runs DIR`` where the
    store is not ``runs/``, `` --tracking-uri URI`` with its password masked where it is not
    the store a command finds by default), from the run's checkpoint path (its store's
    ``checkpoints/<run id>/``) and tracking URI; "" for the defaults."""
    runs = checkpoint.parent.parent.parent
    flags = "" if runs == DEFAULT_RUNS_DIR else f" --runs {runs}"
    if tracking_uri and tracking_uri != default_tracking_uri(runs):
        flags += f" --tracking-uri {mask_uri(tracking_uri)}"
    return flags


class TrackingOutageError(TrackingError):
    """The tracking server has not answered for longer than ``tracking.max_outage_s``."""


RECENT = 100  # episodes behind the "recent" success rate and return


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
    #: steps of the vector env taken so far (each moves every robot of every agent once)
    vector_steps: int = 0


def run_dir(spec: RunSpec, parent_id: str) -> Path:
    """The local folder of a run's checkpoints and policies."""
    return spec.tracking.out / "checkpoints" / parent_id


def policy_file_name(algo: str, seed: int) -> str:
    """The file name of a seed's policy, e.g. ``dl-ddpg_seed0.pt`` (``module:attr``: attr's)."""
    return f"{algo.rpartition(':')[2]}_seed{seed}.pt"


class TrackedLoop:
    """Runs a :class:`~navbench.training.trainer.PopulationTrainer` to the spec's budget while
    recording it (see the module docstring). ``observer`` is a front end's
    :class:`~navbench.training.run.TrainObserver`."""

    def __init__(
        self,
        spec: RunSpec,
        tracker: Tracker,
        parent: str,
        children: dict[int, str],
        trainer: Any,
        observer: Any,
    ) -> None:
        from navbench.envs.seeds import VALIDATION_SEED_BASE, evaluation_seeds

        self.spec, self.tracker, self.parent, self.children = spec, tracker, parent, children
        self.trainer, self.observer = trainer, observer
        self.checkpoint = run_dir(spec, parent) / CHECKPOINT_NAME
        self.unsent = self.checkpoint.with_name(UNSENT_NAME)
        self.buffer = MetricBuffer(
            tracker,
            flush_every=FLUSH_EVERY_S,
            background=metric_writer_wanted(),
            writer_now=core_spare,
        )
        self.checkpointed = CHECKPOINTED_TAG in tracker.get_run(parent).data.tags
        if self.unsent.exists():  # a run stopped by an outage: its rows go first
            self.buffer.load(self.unsent)
            self._await_tracking()
        # steps already in MLflow (a resumed run logged some after its last checkpoint)
        self.logged = {a: tracker.last_step(r, "episode_return") for a, r in children.items()}
        self.validated = {a: tracker.last_step(r, "val_success_rate") for a, r in children.items()}
        self.recent: dict[int, deque[bool]] = {a: deque(maxlen=RECENT) for a in children}
        self.returns: dict[int, deque[float]] = {a: deque(maxlen=RECENT) for a in children}
        self.validation_seeds = evaluation_seeds(
            spec.train.validation_episodes, VALIDATION_SEED_BASE
        )
        self.last_save = trainer.progress.vector_steps
        self.clock = (time.perf_counter(), trainer.progress.vector_steps)
        self.threads_logged: tuple[int, int] | None = None  # (threads, trials) last logged
        self.learning_said: set[int] = set()  # agents the observer heard learn (see below)

    def _warn_if_never_learned(self) -> None:
        """A ``UserWarning`` (one line) when the budget ran out before learning started: the
        policies saved are the untrained networks."""
        population = self.trainer.population
        if population.ready():
            return
        starts = getattr(self.spec.algo.agent_config(), "learning_starts", None)
        needed = f" ({starts:,})" if isinstance(starts, int) else ""
        stored = self.trainer.progress.vector_steps * self.trainer.robots_per_agent
        warnings.warn(
            f"learning never started: each agent stored {stored:,} transitions, fewer than "
            f"algo.learning_starts{needed}, so its policy is the untrained network; give "
            "more train.episodes or a smaller algo.learning_starts",
            UserWarning,
            stacklevel=2,
        )

    def run(self, should_stop: Callable[[], bool] | None) -> TrainOutcome:
        """Train until the budget or ``should_stop``; returns the outcome. An exception
        mid-step marks the runs KILLED and keeps the last checkpoint (the state in memory
        is not consistent)."""
        total = self.spec.train.episodes
        self.observer.started(self.spec, self.parent, list(self.trainer.progress.episodes))
        for agent, episodes in enumerate(self.trainer.progress.episodes):  # a resumed run
            self._say_if_learning(agent, episodes)  # learns from its first step
        limit = self.spec.tracking.max_outage_s

        def stop() -> bool:
            return self.buffer.outage_s() > limit or bool(should_stop and should_stop())

        try:
            finished = self.trainer.run(total, callback=self.on_records, should_stop=stop)
        except BaseException:
            if self.buffer.flush():
                self._set_status("KILLED")
            raise
        finally:
            self.buffer.close()  # the writer process: what follows is sent in-process
        if finished:
            for agent in self.children:
                self.validate(agent, total)
            self._warn_if_never_learned()
        self.save()
        # a finished run waits for an absent server up to the limit, a stopped one does not
        self._await_tracking(self.spec.tracking.max_outage_s if finished else 0.0, should_stop)
        policies = self.save_policies() if finished else {}
        self.buffer.flush()
        self._set_status("FINISHED" if finished else "KILLED")
        return TrainOutcome(
            parent_run_id=self.parent,
            child_run_ids=dict(self.children),
            finished=finished,
            checkpoint=self.checkpoint,
            policies=policies,
            artifact_uri=self.tracker.get_run(self.parent).info.artifact_uri,
            tracking_uri=self.tracker.uri,
            episodes=[min(e, total) for e in self.trainer.progress.episodes],
            vector_steps=self.trainer.progress.vector_steps,
        )

    def on_records(self, records: list[Any]) -> None:
        """Log finished episodes, validate on schedule, report progress, checkpoint."""
        with phase("logging"):
            self._log(records)

    def _log(self, records: list[Any]) -> None:
        now, steps = time.perf_counter(), self.trainer.progress.vector_steps
        sps = (
            (steps - self.clock[1]) * self.trainer.robots_per_agent / max(now - self.clock[0], 1e-9)
        )
        self.clock = (now, steps)
        self._log_threads(steps)
        every = self.spec.train.validate_every
        for r in records:
            a = r.agent
            self.recent[a].append(r.success)
            self.returns[a].append(r.episode_return)
            if r.episode > self.logged[a]:
                self.buffer.add(self.children[a], episode_metrics(r, sps))
                self.logged[a] = r.episode
            if every and r.episode % every == 0:
                self.validate(a, r.episode)
            recent, returns = self.recent[a], self.returns[a]
            success, mean_return = sum(recent) / len(recent), sum(returns) / len(returns)
            self._say_if_learning(a, r.episode)
            self.observer.progressed(a, r.episode, success, mean_return, sps)
        if steps - self.last_save >= self.spec.train.checkpoint_every:
            self.save()
            self.last_save = steps

    def _say_if_learning(self, agent: int, episode: int) -> None:
        """Tell the observer, once per agent, that its learning has begun (its optional
        ``learning_started(agent, episode)``: a display times what is left from there, not
        from the fast random exploration before)."""
        if agent in self.learning_said or not self.trainer.population.ready():
            return
        self.learning_said.add(agent)
        hook = getattr(self.observer, "learning_started", None)
        if hook is not None:
            hook(agent, episode)

    def _log_threads(self, steps: int) -> None:
        """Log torch's thread count in use (metric ``torch_threads`` of the parent run, step =
        vector steps): the count set at the first call, then each choice of a
        :class:`~navbench.training.threads.ThreadChoice` as its trial ends (the same count
        again included, so the record shows every trial), or a change of a fixed count."""
        import torch

        choice = self.trainer.thread_choice
        chosen = None if choice is None else choice.chosen
        if choice is not None and chosen is None and self.threads_logged is not None:
            return  # a first trial is running: its counts come and go
        threads = torch.get_num_threads() if chosen is None else chosen
        state = (threads, 0 if choice is None else len(choice.trials))
        if state != self.threads_logged:
            self.buffer.add(self.parent, [("torch_threads", float(threads), steps)])
            self.threads_logged = state

    def validate(self, agent: int, episode: int) -> None:
        """Log agent ``agent``'s success rate on the validation scenarios at ``episode`` (once
        per episode, also across a resume)."""
        from navbench.envs.rollout import run_episodes, success_rate

        if episode <= self.validated[agent]:
            return
        spec = self.spec
        with phase("validation"):
            results = run_episodes(
                self.trainer.policy(agent), self.validation_seeds, spec.env.params(), spec.env.name
            )
        rate = success_rate(results)
        self.buffer.add(self.children[agent], [("val_success_rate", rate, episode)])
        self.validated[agent] = episode
        self.observer.validated(agent, episode, rate)

    def save(self) -> None:
        """Flush metrics, write the checkpoint atomically and copy it to the parent run; while
        the tracking server is away, write the unsent metrics beside it instead."""
        sent = self.buffer.flush()
        with phase("checkpoint"):
            if not sent:  # the rows first: killed between the two writes, the older
                self.buffer.spool(self.unsent)  # checkpoint replays rows already spooled
            self.trainer.save(self.checkpoint)
            if sent:
                try:
                    self.tracker.log_artifact(self.parent, self.checkpoint, "checkpoints")
                    self.unsent.unlink(missing_ok=True)
                    self._mark_checkpointed()
                except Exception as error:
                    if not is_unreachable(error):
                        raise
                    self.buffer.spool(self.unsent)  # gone mid-upload: copied once it is back
        self.observer.checkpointed(self.checkpoint)

    def _mark_checkpointed(self) -> None:
        """Tag the run once its first checkpoint is in the store (:data:`CHECKPOINTED_TAG`)."""
        if not self.checkpointed:
            self.tracker.set_tag(self.parent, CHECKPOINTED_TAG, "1")
            self.checkpointed = True

    def _await_tracking(
        self, limit: float | None = None, should_stop: Callable[[], bool] | None = None
    ) -> None:
        """Return once every queued metric is sent and the last checkpoint copied to the run;
        raise :class:`TrackingOutageError` when the server has been away for longer than
        ``limit`` seconds (default ``tracking.max_outage_s``) or ``should_stop`` turns true
        while it waits (a Ctrl-C; not a sweep's trial pruned before the wait began; the
        checkpoint and the unsent metrics stay on disk)."""
        limit = self.spec.tracking.max_outage_s if limit is None else limit
        before = bool(should_stop and should_stop())
        while not self.buffer.flush():
            asked = not before and bool(should_stop and should_stop())
            if asked or self.buffer.outage_s() > limit:
                why = "stopped while waiting" if asked else "tracking.max_outage_s"
                raise TrackingOutageError(
                    f"{why}: the MLflow server at {mask_uri(self.tracker.uri)} has not "
                    f"answered for {self.buffer.outage_s():.0f} s; training stopped at its "
                    f"checkpoint {self.checkpoint}; when the server is back: navbench train "
                    f"--resume {self.parent}{store_flags(self.checkpoint, self.tracker.uri)}"
                )
            time.sleep(WAIT_S)
        if self.unsent.exists():  # metrics sent: the checkpoint written meanwhile goes too
            self.tracker.log_artifact(self.parent, self.checkpoint, "checkpoints")
            self.unsent.unlink()
            self._mark_checkpointed()

    def save_policies(self) -> dict[int, Path]:
        """Write every agent's policy file and log it to its seed's run and the parent run;
        returns the paths by agent."""
        policies = {}
        folder = self.checkpoint.parent / "policies"
        for agent, child in self.children.items():
            name = policy_file_name(self.spec.algo.name, self.trainer.seeds[agent])
            policy = self.trainer.policy(agent)
            policy.metadata["eval"] = self.spec.eval.model_dump(mode="json")  # its defaults
            policy.metadata["experiment"] = self.spec.tracking.experiment  # for --env-from
            path = policy.save(folder / name)
            policies[agent] = path
            self.tracker.log_artifact(child, path, "policy")
            self.tracker.log_artifact(self.parent, path, "policies")
        return policies

    def _set_status(self, status: str) -> None:
        for run_id in [*self.children.values(), self.parent]:
            self.tracker.set_status(run_id, status)


def episode_metrics(record: Any, sps: float) -> list[tuple[str, float, int]]:
    """The MLflow metrics of one finished episode (step = the agent's episode number)."""
    r, step = record, record.episode
    rows = [
        ("episode_return", r.episode_return, step),
        ("episode_length", r.length, step),
        ("success", float(r.success), step),
        ("collision", float(r.collision), step),
        ("timeout", float(r.timeout), step),
        ("env_steps", r.env_steps, step),
        ("steps_per_second", sps, step),
    ]
    return rows + [(f"reward_{k}", v, step) for k, v in r.reward_terms.items()]
