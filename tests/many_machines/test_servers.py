"""navbench against a real MLflow tracking server and a real PostgreSQL (tests/servers.py)."""

import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from navbench.cli import app
from navbench.reporting.tables import collect
from navbench.tracking import Tracker
from tests.servers import create_database
from tests.tiny_specs import tiny_spec

pytestmark = pytest.mark.servers

runner = CliRunner()


def _ok(*args):
    result = runner.invoke(app, [str(a) for a in args])
    assert result.exit_code == 0, result.output
    return result.output


def test_train_evaluate_and_report_through_the_tracking_server(servers, tmp_path):
    spec = tiny_spec(episodes=6, validate_every=3, validation_episodes=3, experiment="served")
    (tmp_path / "tiny.yaml").write_text(yaml.safe_dump(spec))
    out = tmp_path / "runs"
    trained = _ok("train", tmp_path / "tiny.yaml", "--tracking-uri", servers.mlflow, "--runs", out)
    run_id = next(
        line.split()[-1] for line in trained.splitlines() if "finished MLflow run" in line
    )
    # a fresh folder: everything, policies included, comes from the server
    elsewhere = tmp_path / "elsewhere"
    uri = ["--tracking-uri", servers.mlflow, "--runs", elsewhere]
    _ok("evaluate", run_id, "--episodes", "3", "--obstacles", "0,3", "--no-spl", *uri)
    _ok("report", "--experiment", "served", "--out", tmp_path / "report", "--no-figures", *uri)
    assert "td3-train" in (tmp_path / "report" / "report.md").read_text()
    run = Tracker.connect(servers.mlflow, elsewhere, create=False).get_run(run_id)
    assert run.info.status == "FINISHED" and run.data.params["train.episodes"] == "6"


def test_a_sweep_on_a_database_the_server_lacks_is_one_line(servers, tmp_path):
    """The server answers, but the URL names no database of it: optuna's traceback before."""
    spec = tiny_spec(episodes=6, validate_every=3, validation_episodes=3, experiment="x")
    (tmp_path / "tiny.yaml").write_text(yaml.safe_dump(spec))
    tau = {"type": "categorical", "choices": [0.001, 0.01]}
    sweep = {"base": "tiny.yaml", "study": "s", "space": {"algo.tau": tau}}
    (tmp_path / "sweep.yaml").write_text(yaml.safe_dump(sweep))
    url = f"{servers.postgres}/no_such_database"
    out = tmp_path / "runs"
    args = ["sweep", tmp_path / "sweep.yaml", "--storage", url, "--runs", out]
    result = runner.invoke(app, [str(a) for a in args])
    assert result.exit_code == 2, result.output
    (line,) = result.output.strip().splitlines()
    assert line.startswith("error: --storage: postgresql") and "no_such_database" in line
    assert "does not exist" in line and not out.exists()


def test_a_campaign_of_two_workers_on_postgres(servers, tmp_path):
    create_database(servers.postgres, "campaign")
    base = tiny_spec(episodes=6, validate_every=3, validation_episodes=3, experiment="campaign")
    base["eval"] = {"episodes": 3, "obstacles": [0, 3]}
    (tmp_path / "base.yaml").write_text(yaml.safe_dump(base))
    grid = {"algo.name": ["td3", "ddpg"], "train.seeds": [[0], [1]]}
    campaign = {"base": "base.yaml", "study": "served", "evaluate": True, "grid": grid}
    (tmp_path / "campaign.yaml").write_text(yaml.safe_dump(campaign))
    out = tmp_path / "runs"
    storage = servers.database("campaign")
    args = ["sweep", tmp_path / "campaign.yaml", "--workers", "2", "--storage", storage]
    _ok(*args, "--tracking-uri", servers.mlflow, "--runs", out)
    trials = pd.read_csv(out / "sweeps" / "served" / "trials.csv")
    ran = trials[trials["state"] == "COMPLETE"]
    points = set(zip(ran["param.algo.name"], ran["param.train.seeds"], strict=True))
    assert len(ran) == 4 and len(points) == 4
    rows = collect(Tracker.connect(servers.mlflow, out, create=False), "campaign")
    seeds = {
        row.label: {r.seed for results in row.conditions.values() for r in results} for row in rows
    }
    assert seeds == {"td3-train": {"0", "1"}, "ddpg-train": {"0", "1"}}


def _own_server(servers, tmp_path, name):
    """A tracking server of the test's own (so it can be stopped) on a fresh database."""
    from tests.servers import start_mlflow

    create_database(servers.postgres, name)
    artifacts = tmp_path / "artifacts"
    artifacts.mkdir()
    backend = servers.database(name)
    uri, process = start_mlflow(backend, artifacts)
    return backend, artifacts, uri, process


def _logged_once(tracker, run_id, episodes):
    """Every seed's episodes 1..episodes are in MLflow once; returns their rows."""
    parent = tracker.get_run(run_id)
    rows = []
    for child in tracker.children(run_id, parent.info.experiment_id):
        history = tracker.metric_history(child.info.run_id, "episode_return")
        assert sorted(m.step for m in history) == list(range(1, episodes + 1))
        rows += history
    return parent, rows


def _pause_at_episode(monkeypatch, episode):
    """Seed 0's ``episode`` waits in the training loop until the test says go; returns the
    events (reached, go). An outage started between them begins at a fixed point of the
    training, past its start-up calls and before its end: under load, an outage started after
    a time could begin once the training had made its last call and test nothing (seen in CI)."""
    import threading

    from navbench.training import tracked_loop

    reached, go = threading.Event(), threading.Event()
    metrics = tracked_loop.episode_metrics

    def episode_metrics(record, sps):
        if record.agent == 0 and record.episode == episode:
            reached.set()
            assert go.wait(300), "the test never let the training go on"
        return metrics(record, sps)

    monkeypatch.setattr(tracked_loop, "episode_metrics", episode_metrics)
    return reached, go


def test_a_training_outlives_a_long_tracking_server_outage(servers, tmp_path, monkeypatch):
    """The server is away for 20 s, much longer than the client's retries (none here): the
    training goes on meanwhile, its metrics wait and are written when a new server comes up on
    the same port and store, every episode once, and the checkpoint reaches the run. The
    server goes away at seed 0's 10th of 60 episodes."""
    import threading
    import time

    from tests.servers import start_mlflow, stop_mlflow

    monkeypatch.setenv("MLFLOW_HTTP_REQUEST_MAX_RETRIES", "0")
    backend, artifacts, uri, process = _own_server(servers, tmp_path, "outage")
    port = int(uri.rsplit(":", 1)[1])
    spec = tiny_spec(episodes=60, validate_every=20, validation_episodes=3, experiment="outage")
    (tmp_path / "tiny.yaml").write_text(yaml.safe_dump(spec))
    times = {}
    reached, go = _pause_at_episode(monkeypatch, 10)

    def outage():
        try:
            if reached.wait(300):
                stop_mlflow(process)
                times["down"] = time.time()
        finally:
            go.set()  # the training goes on whatever happened here
        time.sleep(20.0)
        times["process"] = start_mlflow(backend, artifacts, port)[1]
        times["up"] = time.time()

    thread = threading.Thread(target=outage)
    thread.start()
    try:
        trained = _ok("train", tmp_path / "tiny.yaml", "--tracking-uri", uri, "--runs", tmp_path)
        thread.join()
        run_id = next(
            line.split()[-1] for line in trained.splitlines() if "finished MLflow run" in line
        )
        assert "down" in times, "the server was not stopped at the training's 10th episode"
        tracker = Tracker.connect(uri, tmp_path, create=False)
        parent, rows = _logged_once(tracker, run_id, 60)
        assert parent.info.status == "FINISHED"
        made_while_down = [m for m in rows if times["down"] < m.timestamp / 1000 < times["up"]]
        assert made_while_down  # it trained while the server was away
        assert "checkpoints" in [f.path for f in tracker.client.list_artifacts(run_id)]
    finally:
        thread.join()
        if "process" in times:
            stop_mlflow(times["process"])


def test_past_its_bound_an_outage_stops_the_run_for_resume(servers, tmp_path, monkeypatch):
    """The server stays away longer than tracking.max_outage_s: the training stops with one
    line, its checkpoint and its unsent metrics on disk; once a server is back, --resume sends
    them and finishes the run, every episode once."""
    import threading

    from tests.servers import start_mlflow, stop_mlflow

    monkeypatch.setenv("MLFLOW_HTTP_REQUEST_MAX_RETRIES", "0")
    backend, artifacts, uri, process = _own_server(servers, tmp_path, "gone")
    port = int(uri.rsplit(":", 1)[1])
    spec = tiny_spec(episodes=400, validate_every=100, validation_episodes=3, experiment="gone")
    spec["tracking"]["max_outage_s"] = 3
    (tmp_path / "tiny.yaml").write_text(yaml.safe_dump(spec))

    reached, go = _pause_at_episode(monkeypatch, 10)

    def outage():  # at seed 0's 10th episode, the server goes away for good
        try:
            if reached.wait(300):
                stop_mlflow(process)
        finally:
            go.set()

    thread = threading.Thread(target=outage)
    thread.start()
    args = ["train", str(tmp_path / "tiny.yaml"), "--tracking-uri", uri, "--runs", str(tmp_path)]
    stopped = runner.invoke(app, args)
    thread.join()
    assert stopped.exit_code == 1, stopped.output
    said = " ".join(stopped.output.split())  # rich wraps long lines
    assert "error: tracking.max_outage_s: the MLflow server at" in said
    assert "has not answered for" in said
    run_id = said.split("--resume")[1].split()[0]
    folder = tmp_path / "checkpoints" / run_id
    assert (folder / "trainer.pt").exists() and (folder / "unsent_metrics.json").exists()
    process = start_mlflow(backend, artifacts, port)[1]
    try:
        _ok("train", "--resume", run_id, "--tracking-uri", uri, "--runs", tmp_path)
        tracker = Tracker.connect(uri, tmp_path, create=False)
        parent, _ = _logged_once(tracker, run_id, 400)
        assert parent.info.status == "FINISHED"
        assert not (folder / "unsent_metrics.json").exists()
    finally:
        stop_mlflow(process)


def test_the_metric_writer_outlives_a_server_that_goes_away_and_comes_back(
    servers, tmp_path, monkeypatch
):
    """Timed flushes go through the writer process while the server answers; while it is
    away the rows wait in the loop's process, which finds the server back on the same port and
    store and sends them; then the same writer takes over again. Every row arrives once."""
    from navbench.training.metric_buffer import MetricBuffer
    from tests.servers import start_mlflow, stop_mlflow

    monkeypatch.setenv("MLFLOW_HTTP_REQUEST_MAX_RETRIES", "0")
    backend, artifacts, uri, process = _own_server(servers, tmp_path, "writer")
    port = int(uri.rsplit(":", 1)[1])
    tracker = Tracker.connect(uri, tmp_path)
    run_id = tracker.client.create_run(tracker.experiment_id("writer")).info.run_id
    sent_here, send = [], tracker.log_stamped
    monkeypatch.setattr(
        tracker,
        "log_stamped",
        lambda r, rows: (sent_here.extend(s for *_, s, _ in rows), send(r, rows)),
    )
    buffer = MetricBuffer(tracker, flush_every=0.0, retry_every=0.0, background=True)

    def add(steps):
        for step in steps:
            buffer.add(run_id, [("x", step / 7, step)])

    try:
        add(range(1, 51))
        assert buffer.flush()
        writer = buffer.writer.pid
        stop_mlflow(process)
        add(range(51, 101))
        assert not buffer.flush() and buffer.outage_s() > 0
        process = start_mlflow(backend, artifacts, port)[1]
        add(range(101, 151))
        assert buffer.flush() and buffer.outage_s() == 0
        assert buffer.writer.pid == writer
        buffer.close()
        assert sorted(m.step for m in tracker.metric_history(run_id, "x")) == list(range(1, 151))
        assert sorted(sent_here) == list(range(51, 102))  # the rest went through the writer
    finally:
        buffer.close()
        stop_mlflow(process)


def test_the_papers_campaign_by_two_workers_gives_one_row_per_algorithm(servers, tmp_path):
    """The reproduction's grid (examples/paper/campaign.yaml: 3 algorithms x 3 seeds over the
    shared setup) at a tiny budget, by two workers on PostgreSQL reporting to the server."""
    from pathlib import Path

    paper = Path(__file__).resolve().parents[2] / "examples" / "paper"
    campaign = yaml.safe_load((paper / "campaign.yaml").read_text())
    campaign["base"] = str(paper / campaign["base"])
    campaign["set"] = {
        **campaign["set"],
        "tracking.experiment": "paper-campaign-small",
        "train.validation_episodes": 3,
        "train.robots_per_agent": 2,
        "eval.episodes": 3,
        "eval.obstacles": [100],
    }
    (tmp_path / "campaign.yaml").write_text(yaml.safe_dump(campaign))
    create_database(servers.postgres, "paper")
    out = tmp_path / "runs"
    args = ["sweep", tmp_path / "campaign.yaml", "--workers", 2, "--episodes", 4]
    _ok(
        *args,
        "--storage",
        servers.database("paper"),
        "--tracking-uri",
        servers.mlflow,
        "--runs",
        out,
    )
    rows = collect(Tracker.connect(servers.mlflow, out, create=False), "paper-campaign-small")
    seeds = {
        row.label: {r.seed for results in row.conditions.values() for r in results} for row in rows
    }
    every = {"0", "1", "2"}
    assert seeds == {"dl-ddpg-train": every, "ddpg-train": every, "td3-train": every}
