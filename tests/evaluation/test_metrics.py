"""Metrics declared once, and a condition's MLflow key written and read in one module."""

import math
from dataclasses import replace

import numpy as np
import pytest

from navbench.evaluation import metrics
from navbench.evaluation.conditions import Condition, parse_metric
from navbench.evaluation.episodes import EpisodeResult


def _episode(success, steps=10, collision=False, path=20.0, clearance=0.4):
    return EpisodeResult(
        seed=0,
        success=success,
        collision=collision,
        timeout=not (success or collision),
        steps=steps,
        time_s=float(steps),
        path_length_m=path,
        start_goal_distance_m=15.0,
        min_clearance_m=clearance,
        episode_return=0.0,
        shortest_path_m=16.0,
    )


@pytest.mark.parametrize(
    "cond",
    [
        Condition(150, "none", 0.0, 0.0),
        Condition(0, "runaway", 0.05, 0.1),
        Condition(7, "delay", 1e-05, 2.5),
    ],
)
def test_a_conditions_metric_name_reads_back(cond):
    assert parse_metric(cond.metric("success_rate")) == (cond, "success_rate")
    assert Condition.from_key(cond.key) == cond
    assert parse_metric("episode_return") is None and parse_metric("eval/whatever/x") is None


def test_summarize_computes_every_declared_metric():
    results = [
        _episode(True, 10, path=20.0),
        _episode(True, 20, path=16.0),
        _episode(False, 30, True),
    ]
    row = metrics.summarize(results)
    assert list(row) == metrics.logged_columns()
    assert row["episodes"] == 3 and row["success_rate"] == pytest.approx(2 / 3)
    assert row["collision_rate"] == pytest.approx(1 / 3) and row["timeout_rate"] == 0.0
    assert row["mean_time_s"] == 15.0 and row["time_low_s"] < 15.0 < row["time_high_s"]
    assert row["spl"] == pytest.approx((16 / 20 + 16 / 16 + 0) / 3)
    assert math.isnan(metrics.summarize([])["success_rate"])


def test_a_new_metric_is_one_declaration(monkeypatch):
    from navbench.cli.display import evaluation_table

    extra = metrics.Metric(
        "mean_steps",
        "steps per episode",
        lambda r: {"mean_steps": sum(e.steps for e in r) / len(r) if r else math.nan},
        "steps",
        lambda row: f"{row['mean_steps']:.1f}",
    )
    monkeypatch.setattr(metrics, "METRICS", (*metrics.METRICS, extra))
    row = metrics.summarize([_episode(True, 10), _episode(True, 30)])
    assert row["mean_steps"] == 20.0 and "mean_steps" in metrics.logged_columns()
    ident = {"algo": "x", "seed": 0, "obstacles": 0, "fault": "none", "fault_prob": 0.0}
    table = evaluation_table([{**ident, "sensor_noise": 0.0, **row}])
    assert [c.header for c in table.columns][-1] == "steps"


def _mean_speed(trajectory) -> float:
    """A metric only this test module knows: the mean speed after each step (m/s)."""
    return float(trajectory.speed[1:].mean()) if trajectory.steps else math.nan


@pytest.fixture
def mean_speed_metric():
    metric = metrics.register_metric(
        metrics.Metric(
            "mean_speed_mps",
            "mean speed over the episode (m/s)",
            title="v m/s",
            unit="m/s",
            episode=_mean_speed,
            table="motion",
            report="mean speed (m/s)",
        )
    )
    yield metric
    metrics.unregister_metric(metric.name)


def test_a_metric_declared_here_alone_reaches_every_output(mean_speed_metric, tmp_path):
    """evaluate's table, episodes.csv, summary.csv, MLflow and the report's tables."""
    import pandas as pd

    from navbench.tracking import Tracker
    from tests.conftest import invoke_ok

    runs, out = tmp_path / "runs", tmp_path / "out"
    args = ["--algo", "reactive", "--obstacles", "0,6", "--episodes", "12", "--runs", runs]
    shown = invoke_ok("evaluate", *args, "--experiment", "speed", "--out", out)
    assert "v m/s" in shown
    episodes = pd.read_csv(out / "episodes.csv")
    assert episodes["mean_speed_mps"].between(0.0, 2.0).all()
    summary = pd.read_csv(out / "summary.csv")
    per_count = episodes.groupby("obstacles")["mean_speed_mps"].mean()
    np.testing.assert_allclose(summary.set_index("obstacles")["mean_speed_mps"], per_count)
    assert (summary["mean_speed_mps_low"] < summary["mean_speed_mps"]).all()

    tracker = Tracker.connect(None, runs, create=False)
    (run,) = tracker.search_runs([tracker.experiment_by_name("speed").experiment_id])
    logged = run.data.metrics["eval/obstacles_6/none_0/noise_0/mean_speed_mps"]
    assert logged == pytest.approx(per_count[6])

    invoke_ok("report", "--experiment", "speed", "--runs", runs, "--out", tmp_path / "r",
              "--no-figures")  # fmt: skip
    tables = pd.read_csv(tmp_path / "r" / "tables.csv")
    cell = tables[
        (tables["table"] == "navigation_metrics_6") & (tables["column"] == "mean speed (m/s)")
    ]
    assert cell["mean"].iloc[0] == pytest.approx(per_count[6], abs=1e-4)
    assert "mean speed (m/s)" in (tmp_path / "r" / "report.md").read_text()


def test_a_metric_name_is_registered_once():
    with pytest.raises(ValueError, match="metric 'spl' is already registered"):
        metrics.register_metric(metrics.Metric("spl", "again"))
    with pytest.raises(ValueError, match="column 'time_low_s' is another's"):
        metrics.register_metric(metrics.Metric("t", "", lambda r: {"t": 0.0, "time_low_s": 0.0}))
    with pytest.raises(ValueError, match="letters, digits and _ only"):
        metrics.register_metric(metrics.Metric("eval/x", "a slash would split the MLflow key"))


def test_collision_and_timeout_rates_have_their_wilson_bounds():
    from navbench.evaluation.stats import wilson_interval

    results = [_episode(False, collision=True)] * 3 + [_episode(False)] + [_episode(True)] * 6
    row = metrics.summarize(results)
    assert (row["collision_rate_low"], row["collision_rate_high"]) == wilson_interval(3, 10)
    assert (row["timeout_rate_low"], row["timeout_rate_high"]) == wilson_interval(1, 10)
    assert {"collision_rate_low", "timeout_rate_high"} <= set(metrics.logged_columns())


def test_a_t_interval_of_a_time_or_clearance_does_not_go_below_zero():
    # two successes, 1 s and 100 s: the t interval (12.7 on one degree of freedom) spans 0
    row = metrics.summarize([_episode(True, 1, clearance=0.01), _episode(True, 100, clearance=3)])
    assert row["time_low_s"] == 0.0 and row["time_high_s"] > 100.0
    assert row["mean_min_clearance_m_low"] == 0.0


def test_a_mean_clearance_interval_stays_under_the_clearance_cap():
    """Half the episodes at the 1 m cap gave a mean clearance interval up to 1.037 m (a walk)."""
    row = metrics.summarize([_episode(True, clearance=c) for c in (1.0, 1.0, 1.0, 0.5, 0.7)])
    assert row["mean_min_clearance_m"] == pytest.approx(0.84)
    assert row["mean_min_clearance_m_high"] == 1.0 and row["mean_min_clearance_m_low"] < 0.84
    # below the cap the t interval stands (the mean may lie past the largest value seen)
    row = metrics.summarize([_episode(True, clearance=c) for c in (0.2, 0.6)])
    assert row["mean_min_clearance_m_high"] > 0.6


def test_spl_leaves_out_an_episode_whose_plan_has_no_length():
    at_goal = replace(_episode(True), shortest_path_m=0.0, path_length_m=0.0)
    row = metrics.summarize([at_goal, _episode(True, path=20.0)])
    assert row["spl"] == pytest.approx(16 / 20) and row["solvable_rate"] == 1.0
