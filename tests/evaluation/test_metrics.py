"""Metrics declared once, and a condition's MLflow key written and read in one module."""

import math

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
