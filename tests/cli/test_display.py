"""The training display's plain lines (logs, CI): what they say and how steps/s is smoothed."""

import io
from types import SimpleNamespace

from rich.console import Console

from navbench.cli import display as shown


def _spec(episodes):
    algo = SimpleNamespace(name="td3", variant=lambda: "td3")
    train = SimpleNamespace(episodes=episodes, seeds=[7])
    return SimpleNamespace(
        algo=algo,
        train=train,
        env=SimpleNamespace(name="w"),
        tracking=SimpleNamespace(experiment="e", run_name=None),
    )


def test_a_plain_progress_line_has_elapsed_time_time_left_and_a_smoothed_speed(monkeypatch):
    """Seen: lines said only episodes, success, return and the last interval's steps/s."""
    clock = iter([0.0, 0.0, 60.0, 120.0])
    monkeypatch.setattr(shown.time, "monotonic", lambda: next(clock))
    out = io.StringIO()
    display = shown.TrainDisplay(Console(file=out, width=200), quiet=False)
    display.started(_spec(100), "run", [20])  # resumed at episode 20
    display.learning_started(0, 20)  # learning from the start (its buffer was saved)
    display.progressed(0, 30, 0.5, 1.0, 1000.0)  # 10 episodes in 60 s: 70 more take 7 min
    display.progressed(0, 40, 0.5, 1.0, 0.0)
    lines = out.getvalue().splitlines()
    assert lines[1] == (
        "seed 7: 30/100 episodes, recent success 50%, return 1.0, 1000 steps/s, "
        "1 min 00 s elapsed, 7 min 00 s left"
    )
    assert "800 steps/s, 2 min 00 s elapsed, 6 min 00 s left" in lines[2]  # 0.2 of the drop


def test_durations_read_as_people_write_them():
    assert [shown.duration(s) for s in (4.4, 185, 3720)] == ["4 s", "3 min 05 s", "1 h 02 min"]


def test_the_run_is_named_as_mlflow_and_latest_know_it(tmp_path):
    """Seen in a walk: ``train best.yaml`` printed ``training dl-ddpg-noise0.00035``; MLflow
    called the run ``best-of-walk-dl-ddpg``, which ``latest:NAME`` needed."""
    out = io.StringIO()
    display = shown.TrainDisplay(Console(file=out, width=300), quiet=False)
    spec = _spec(10)
    spec.tracking.run_name = "best-of-{variant}-[v2]"  # brackets: no rich markup
    display.started(spec, "abc123", [0])
    checkpoint = tmp_path / "runs" / "checkpoints" / "abc123" / "trainer.pt"
    display.summary(SimpleNamespace(parent_run_id="abc123", finished=True, checkpoint=checkpoint,
                                    tracking_uri="", artifact_uri="", policies={}))  # fmt: skip
    text = out.getvalue()
    assert "MLflow run abc123 named best-of-td3-[v2] (experiment e)" in text
    assert "   (or latest:best-of-td3-[v2]; the run's eval:" in text  # after its --runs


def test_time_left_is_timed_from_learning_not_from_the_random_exploration(monkeypatch):
    """Seen in a walk: the first line said "0 s left" (random exploration is many times
    faster than learning: ten episodes in one second here, then ten in ten)."""
    clock = iter([0.0, 0.0, 1.0, 1.0, 11.0])
    monkeypatch.setattr(shown.time, "monotonic", lambda: next(clock))
    out = io.StringIO()
    display = shown.TrainDisplay(Console(file=out, width=200), quiet=False)
    display.started(_spec(100), "run", [0])
    display.progressed(0, 10, 0.0, -5.0, 9000.0)  # exploring: no pace to tell yet
    display.learning_started(0, 10)
    display.progressed(0, 20, 0.1, -4.0, 900.0)  # 10 learning episodes in 10 s: 80 more
    lines = out.getvalue().splitlines()
    assert lines[1].endswith("1 s elapsed, ? left")
    assert lines[2].endswith("11 s elapsed, 1 min 20 s left")  # (not 44 s from 20 in 11)
