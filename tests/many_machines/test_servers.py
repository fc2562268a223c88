"""navbench against a real MLflow tracking server and a real PostgreSQL (tests/servers.py)."""

import pandas as pd
import yaml
from typer.testing import CliRunner

from navbench.cli import app
from navbench.reporting.tables import collect
from navbench.tracking import Tracker
from tests.servers import create_database
from tests.tiny_specs import tiny_spec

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


def test_a_training_outlives_a_tracking_server_restart(servers, tmp_path):
    """The server goes away mid-training and a new one comes up on the same port and store:
    the training finishes and every episode is logged exactly once."""
    import threading
    import time

    from tests.servers import start_mlflow, stop_mlflow

    create_database(servers.postgres, "outage")
    artifacts = tmp_path / "artifacts"
    artifacts.mkdir()
    backend = servers.database("outage")
    uri, process = start_mlflow(backend, artifacts)
    port = int(uri.rsplit(":", 1)[1])
    spec = tiny_spec(episodes=40, validate_every=20, validation_episodes=3, experiment="outage")
    (tmp_path / "tiny.yaml").write_text(yaml.safe_dump(spec))
    restarted = {}

    def outage():
        time.sleep(4.0)  # the training is under way
        stop_mlflow(process)
        restarted["down_at"] = time.monotonic()
        time.sleep(5.0)  # down: the client retries with backoff meanwhile
        restarted["process"] = start_mlflow(backend, artifacts, port)[1]

    thread = threading.Thread(target=outage)
    thread.start()
    try:
        trained = _ok("train", tmp_path / "tiny.yaml", "--tracking-uri", uri, "--runs", tmp_path)
        ended = time.monotonic()
        thread.join()
        assert restarted["down_at"] < ended  # the server went away while it trained
        run_id = next(
            line.split()[-1] for line in trained.splitlines() if "finished MLflow run" in line
        )
        tracker = Tracker.connect(uri, tmp_path, create=False)
        parent = tracker.get_run(run_id)
        assert parent.info.status == "FINISHED"
        for child in tracker.children(run_id, parent.info.experiment_id):
            steps = [m.step for m in tracker.metric_history(child.info.run_id, "episode_return")]
            assert sorted(steps) == list(range(1, 41)), child.data.tags["seed"]
    finally:
        thread.join()
        if "process" in restarted:
            stop_mlflow(restarted["process"])
