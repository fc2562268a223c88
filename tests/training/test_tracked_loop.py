"""A tracked training's metrics through the writer process: every episode once, after a crash
and its resume too, with most rows written by the writer and the writer ended with the run;
on one core, no writer."""

import functools

import pytest

from navbench.spec import load_spec
from navbench.tracking import Tracker
from navbench.training import metric_buffer, tracked_loop
from navbench.training.run import _Silent, open_resume, resume, train
from tests.tiny_specs import tiny_spec

EPISODES = 40


def _started_writers(monkeypatch):
    """Hand the metrics off at every episode; returns the list of writers started."""
    monkeypatch.setattr(tracked_loop, "FLUSH_EVERY_S", 0.0)
    monkeypatch.setattr(tracked_loop, "usable_cores", lambda: 2)
    writers = []
    start_writer = metric_buffer.MetricWriter
    monkeypatch.setattr(
        metric_buffer, "MetricWriter", lambda uri: writers.append(start_writer(uri)) or writers[-1]
    )
    return writers


def _spec(tmp_path, *sets):
    import yaml

    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump(tiny_spec(EPISODES, 20, 3, "writer")))
    return load_spec(path, [f"tracking.out={tmp_path / 'runs'}", *sets])


def test_a_crashed_run_and_its_resume_log_every_episode_once_through_the_writer(
    tmp_path, monkeypatch
):
    writers, sent_here = _started_writers(monkeypatch), []
    send = Tracker.log_stamped

    def log_stamped(self, run_id, rows):
        sent_here.extend(rows)
        send(self, run_id, rows)

    monkeypatch.setattr(Tracker, "log_stamped", log_stamped)
    out = tmp_path / "runs"
    spec = _spec(tmp_path, "train.checkpoint_every=40", "train.threads=1")  # a core spare
    calls = {"n": 0}

    def crash():
        calls["n"] += 1
        if calls["n"] > 200:
            raise RuntimeError("simulated crash")
        return False

    with pytest.raises(RuntimeError, match="simulated crash"):
        train(spec, should_stop=crash)
    tracker = Tracker.connect(None, out, create=False)
    (parent,) = tracker.search_runs(
        [e.experiment_id for e in tracker.experiments()], "tags.`navbench.kind` = 'train'"
    )
    outcome = resume(open_resume(parent.info.run_id, None, out))
    assert outcome.finished
    assert len(writers) == 2  # one for each invocation, both ended with their run
    assert all(writer.process.returncode is not None for writer in writers)
    episode_rows = 0
    for seed_run in outcome.child_run_ids.values():
        steps = [m.step for m in tracker.metric_history(seed_run, "episode_return")]
        assert sorted(steps) == list(range(1, EPISODES + 1))
        episode_rows += len(steps)
    by_loop = sum(1 for key, *_ in sent_here if key == "episode_return")
    assert by_loop < episode_rows / 2  # most went through the writers


@pytest.mark.parametrize("why", ["one core", "torch on every core", "NAVBENCH_METRIC_WRITER=0"])
def test_with_no_core_spare_or_when_told_the_metrics_are_written_in_process(
    why, tmp_path, monkeypatch
):
    """A writer process would take a core the training uses (or a sweep's workers fill the
    cores and say so): none is started."""
    writers = _started_writers(monkeypatch)
    threads = "train.threads=1"
    if why == "one core":
        monkeypatch.setattr(tracked_loop, "usable_cores", lambda: 1)
    elif why == "torch on every core":
        threads = "train.threads=2"
    else:
        monkeypatch.setenv("NAVBENCH_METRIC_WRITER", "0")
    outcome = train(_spec(tmp_path, "train.episodes=6", threads))
    assert outcome.finished and writers == []


def test_a_run_killed_after_a_flush_half_sent_resumes_with_every_row_of_every_episode(
    tmp_path, monkeypatch
):
    """Batches end mid-episode; the server goes away after one has landed and the run dies
    before its next checkpoint: the resume, logging from the last ``episode_return`` MLflow
    holds, leaves no row of any episode out."""
    monkeypatch.setattr(tracked_loop, "FLUSH_EVERY_S", 3600.0)
    monkeypatch.setattr(tracked_loop, "usable_cores", lambda: 1)  # in-process
    buffer = functools.partial(metric_buffer.MetricBuffer, max_rows=60)  # flushes of 5 episodes
    monkeypatch.setattr(tracked_loop, "MetricBuffer", buffer)
    monkeypatch.setattr(metric_buffer, "MAX_BATCH", 25)  # two episodes and a row
    send, state = Tracker.log_stamped, {"batches": 0, "down": False, "armed": True}

    def log_stamped(self, run_id, rows):
        if state["down"]:
            raise RuntimeError(f"API request to {self.uri} failed with exception: refused")
        send(self, run_id, rows)
        state["batches"] += 1
        state["down"] = state["armed"] and state["batches"] == 10  # away mid-flush

    monkeypatch.setattr(Tracker, "log_stamped", log_stamped)

    def crash():
        if state["down"]:
            raise RuntimeError("simulated crash")
        return False

    out = tmp_path / "runs"
    with pytest.raises(RuntimeError, match="simulated crash"):
        train(_spec(tmp_path, "train.checkpoint_every=60"), should_stop=crash)
    state.update(down=False, armed=False)
    tracker = Tracker.connect(None, out, create=False)
    (parent,) = tracker.search_runs(
        [e.experiment_id for e in tracker.experiments()], "tags.`navbench.kind` = 'train'"
    )
    assert not list(out.glob("**/unsent_metrics.json"))  # the unsent rows died with the run
    outcome = resume(open_resume(parent.info.run_id, None, out))
    assert outcome.finished
    for seed_run in outcome.child_run_ids.values():
        for key in ("episode_return", "episode_length", "success", "env_steps"):
            steps = [m.step for m in tracker.metric_history(seed_run, key)]
            assert sorted(steps) == list(range(1, EPISODES + 1)), key


def test_a_run_killed_while_saving_its_checkpoint_in_an_outage_loses_no_episode(
    tmp_path, monkeypatch
):
    """With the server away, a checkpoint is written with the unsent rows beside it; a run
    killed between the two writes must not leave a newer checkpoint beside older rows (the
    resume would go on from the checkpoint, and the episodes in between would never be sent)."""
    from navbench.training.trainer import PopulationTrainer

    monkeypatch.setattr(tracked_loop, "FLUSH_EVERY_S", 3600.0)  # flushes at checkpoints only
    monkeypatch.setattr(tracked_loop, "usable_cores", lambda: 1)  # in-process
    send, state = Tracker.log_stamped, {"batches": 0, "down": False, "saves": 0}

    def log_stamped(self, run_id, rows):
        if state["down"]:
            raise RuntimeError(f"API request to {self.uri} failed with exception: refused")
        send(self, run_id, rows)
        state["batches"] += 1

    save = PopulationTrainer.save

    def save_then_die(self, path):
        written = save(self, path)
        state["saves"] += 1
        state["down"] = True  # away after the first checkpoint's rows landed
        if state["saves"] == 3:  # the second checkpoint of the outage: killed right after it
            raise RuntimeError("simulated crash")
        return written

    monkeypatch.setattr(Tracker, "log_stamped", log_stamped)
    monkeypatch.setattr(PopulationTrainer, "save", save_then_die)
    out = tmp_path / "runs"
    with pytest.raises(RuntimeError, match="simulated crash"):
        train(_spec(tmp_path, "train.checkpoint_every=10"))
    state["down"] = False
    monkeypatch.setattr(PopulationTrainer, "save", save)
    tracker = Tracker.connect(None, out, create=False)
    (parent,) = tracker.search_runs(
        [e.experiment_id for e in tracker.experiments()], "tags.`navbench.kind` = 'train'"
    )
    outcome = resume(open_resume(parent.info.run_id, None, out))
    assert outcome.finished
    for seed_run in outcome.child_run_ids.values():
        steps = [m.step for m in tracker.metric_history(seed_run, "episode_return")]
        assert sorted(steps) == list(range(1, EPISODES + 1))


def test_the_printed_resume_command_names_the_store_the_run_is_in(tmp_path, monkeypatch):
    """``navbench train --resume ID`` alone looks in ./runs (or MLFLOW_TRACKING_URI): the
    command printed at a stop or an outage must say where the run is when it is elsewhere."""
    from pathlib import Path

    from navbench.tracking import default_tracking_uri
    from navbench.training.tracked_loop import store_flags

    monkeypatch.delenv("MLFLOW_TRACKING_URI", raising=False)
    here = Path("runs") / "checkpoints" / "abc" / "trainer.pt"
    assert store_flags(here, default_tracking_uri(Path("runs"))) == ""
    there = tmp_path / "store" / "checkpoints" / "abc" / "trainer.pt"
    local = default_tracking_uri(tmp_path / "store")
    assert store_flags(there, local) == f" --runs {tmp_path / 'store'}"
    server = "http://bob:secret@host:5000"
    assert store_flags(here, server) == " --tracking-uri http://bob:***@host:5000"
    monkeypatch.setenv("MLFLOW_TRACKING_URI", server)  # a plain command finds it
    assert store_flags(here, server) == ""


def test_a_stop_asked_while_a_finished_run_waits_for_the_server_ends_the_wait(
    tmp_path, monkeypatch
):
    """A finished training waits up to tracking.max_outage_s (an hour by default) for an
    absent server to take its last rows; Ctrl-C then stopped nothing ("stopping after this
    step") until the hour was over. Asked to stop, it ends the wait with the resume line."""
    monkeypatch.setattr(tracked_loop, "usable_cores", lambda: 1)  # in-process
    monkeypatch.setattr(tracked_loop, "WAIT_S", 0.05)
    send, state = Tracker.log_stamped, {"down": False, "asked": 0}

    def log_stamped(self, run_id, rows):
        if state["down"]:
            raise RuntimeError(f"API request to {self.uri} failed with exception: refused")
        send(self, run_id, rows)

    save = tracked_loop.TrackedLoop.save

    def lose_the_server_then_save(self):
        if min(self.trainer.progress.episodes) >= EPISODES:  # the training is over
            state["down"] = True
        save(self)

    def should_stop():  # ^C once the wait has begun (a stop asked before it is a pruned trial's)
        if state["down"]:
            state["asked"] += 1
        return state["asked"] > 1

    monkeypatch.setattr(Tracker, "log_stamped", log_stamped)
    monkeypatch.setattr(tracked_loop.TrackedLoop, "save", lose_the_server_then_save)
    spec = _spec(tmp_path, "tracking.max_outage_s=30", f"train.checkpoint_every={EPISODES}")
    with pytest.raises(tracked_loop.TrackingOutageError, match=r"^stopped while waiting: ") as e:
        train(spec, should_stop=should_stop)
    assert "navbench train --resume " in str(e.value)
    assert list((tmp_path / "runs").glob("**/unsent_metrics.json"))  # the rows are kept


def test_a_server_gone_while_a_checkpoint_uploads_costs_the_training_nothing(tmp_path, monkeypatch):
    """The rows had just been sent when the server went away in the checkpoint's upload:
    that was a traceback and runs left RUNNING. Now the training goes on and the checkpoint
    reaches the run once the server answers again."""
    monkeypatch.setattr(tracked_loop, "usable_cores", lambda: 1)  # in-process
    upload, state = Tracker.log_artifact, {"failed": 0}

    def log_artifact(self, run_id, path, folder=None):
        if folder == "checkpoints" and state["failed"] == 0:
            state["failed"] += 1
            raise RuntimeError(f"API request to {self.uri} failed with exception: reset")
        return upload(self, run_id, path, folder)

    monkeypatch.setattr(Tracker, "log_artifact", log_artifact)
    outcome = train(_spec(tmp_path, "train.checkpoint_every=10"))
    assert outcome.finished and state["failed"] == 1
    tracker = Tracker.connect(None, tmp_path / "runs", create=False)
    names = [a.path for a in tracker.list_artifacts(outcome.parent_run_id, "checkpoints")]
    assert names == ["checkpoints/trainer.pt"]
    for seed_run in outcome.child_run_ids.values():
        steps = [m.step for m in tracker.metric_history(seed_run, "episode_return")]
        assert sorted(steps) == list(range(1, EPISODES + 1))


def test_a_stop_already_asked_when_the_wait_begins_still_waits_for_the_server(
    tmp_path, monkeypatch
):
    """A sweep's trial pruned at its last validation says "stop" from then on: that must not
    cut the finished run's wait for a server that is away for a moment."""
    monkeypatch.setattr(tracked_loop, "usable_cores", lambda: 1)  # in-process
    monkeypatch.setattr(tracked_loop, "WAIT_S", 0.05)
    send, state = Tracker.log_stamped, {"down": False, "refused": 0}

    def log_stamped(self, run_id, rows):
        if state["down"]:
            state["refused"] += 1
            state["down"] = state["refused"] < 3  # back after three refusals
            raise RuntimeError(f"API request to {self.uri} failed with exception: refused")
        send(self, run_id, rows)

    save = tracked_loop.TrackedLoop.save

    def lose_the_server_then_save(self):
        if min(self.trainer.progress.episodes) >= EPISODES:  # the training is over
            state.update(down=True, pruned=True)
        save(self)

    monkeypatch.setattr(Tracker, "log_stamped", log_stamped)
    monkeypatch.setattr(tracked_loop.TrackedLoop, "save", lose_the_server_then_save)
    spec = _spec(tmp_path, "tracking.max_outage_s=30", f"train.checkpoint_every={EPISODES}")
    outcome = train(spec, should_stop=lambda: state.get("pruned", False))
    assert outcome.finished and state["refused"] == 3


class _Heard:
    """An observer that keeps what it hears: progress and, optionally, learning's start."""

    def __init__(self):
        self.progress, self.learning = [], []

    def started(self, spec, parent_id, episodes_done):
        pass

    def progressed(self, agent, episodes, success, ret, sps):
        self.progress.append((agent, episodes))

    def validated(self, agent, episode, success_rate):
        pass

    def checkpointed(self, path):
        pass

    def learning_started(self, agent, episode):
        self.learning.append((agent, episode))


def test_an_observer_hears_once_per_agent_when_learning_starts_and_at_a_resumed_start(tmp_path):
    """Seen in a walk: the first progress line said "0 s left" from the random exploration's
    pace (learning had not started); a display times what is left from this call on."""
    spec = _spec(tmp_path, "train.checkpoint_every=10", "train.threads=1")
    heard, calls = _Heard(), {"n": 0}

    def stop_midway():
        calls["n"] += 1
        return calls["n"] > 150  # 150 steps of 2 robots: past learning_starts (100)

    outcome = train(spec, observer=heard, should_stop=stop_midway)
    assert not outcome.finished
    assert sorted(agent for agent, _ in heard.learning) == [0, 1]  # once each
    assert all(0 < episode <= max(outcome.episodes) for _, episode in heard.learning)
    again = _Heard()
    resumed = resume(open_resume(outcome.parent_run_id, None, tmp_path / "runs"), again)
    assert resumed.finished
    assert again.learning == [(0, outcome.episodes[0]), (1, outcome.episodes[1])]
    never = _Heard()  # a budget that ends before learning starts: nothing heard
    with pytest.warns(UserWarning, match="learning never started"):
        train(_spec(tmp_path, "train.episodes=2", "algo.learning_starts=1900"), observer=never)
    assert never.learning == [] and never.progress
    spec = _spec(tmp_path, "train.episodes=20", "train.threads=1")
    assert train(spec, observer=_Silent()).finished  # an observer without the hook
