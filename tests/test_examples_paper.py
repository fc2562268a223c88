"""The committed reproduction (examples/paper/) and its powered follow-up (examples/paper/power/):
their policies load and still score as their reports say, on 100 fresh scenarios per policy at
100 obstacles, and every comparison follows from the committed episodes."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from navbench import load_policy
from navbench.evaluation.episodes import evaluation_seeds, run_episodes, success_rate

PAPER = Path(__file__).resolve().parents[1] / "examples" / "paper"
# scenarios used by no training, validation or evaluation run (those start at 1e9 and 2e9)
FRESH_SEED_BASE = 3_000_000_000
EPISODES = 100


POWER = PAPER / "power"


def _committed_policies(folder: Path = PAPER / "policies") -> dict[str, list[Path]]:
    by_name: dict[str, list[Path]] = {}
    for path in sorted(folder.glob("*_seed*.pt")):
        by_name.setdefault(path.stem.rsplit("_seed", 1)[0], []).append(path)
    return by_name


def _every_committed_policy() -> list[tuple[Path, str]]:
    """(report folder, run name) of each committed set of policies."""
    return [(PAPER / "report", name) for name in sorted(_committed_policies())] + [
        (POWER, name) for name in sorted(_committed_policies(POWER / "policies"))
    ]


def test_every_trained_row_of_the_report_has_its_policies():
    tables = pd.read_csv(PAPER / "report" / "tables.csv")
    trained = {run.removesuffix("-train") for run in tables["run"] if run.endswith("-train")}
    policies = _committed_policies()
    assert trained and trained == set(policies)
    assert all(len(files) >= 3 for files in policies.values())  # three seeds or more


@pytest.mark.parametrize(
    ("report", "name"),
    _every_committed_policy(),
    ids=lambda v: v.name if isinstance(v, Path) else v,
)
def test_committed_policies_match_the_committed_table(report, name):
    tables = pd.read_csv(report / "tables.csv")
    cell = tables[
        (tables["table"] == "table2_success")
        & (tables["run"] == f"{name}-train")
        & (tables["column"] == "100 obstacles")
    ].iloc[0]
    seeds = evaluation_seeds(EPISODES, FRESH_SEED_BASE)
    rates = []
    folder = PAPER / "policies" if report == PAPER / "report" else report / "policies"
    for path in _committed_policies(folder)[name]:
        policy = load_policy(path)
        results = run_episodes(policy, seeds, {"n_obstacles": 100})
        rates.append(100 * success_rate(results))
    fresh = float(np.mean(rates))
    # the table's interval (over seeds and its 1 000 episodes per seed), widened by the
    # sampling error of these fresh episodes (99 %, binomial). The table was made on another
    # machine: actions differ in their last bits across CPUs, which may rarely turn an episode's
    # outcome (one episode here is 1 / (100 x seeds) of the rate), far inside this margin.
    p = min(max(fresh / 100, 0.01), 0.99)
    margin = 100 * 2.576 * np.sqrt(p * (1 - p) / (EPISODES * len(rates)))
    assert cell["low"] - margin <= fresh <= cell["high"] + margin, (fresh, dict(cell))


#: The powered answer's report folders: the three campaigns and the ray-only objection
#: (whose outcomes.csv holds its own rows and the ones it is compared with), with their rows.
REPORTS = [(POWER, 15), (POWER / "ray-noise", 21)]


@pytest.mark.parametrize("folder", [f for f, _ in REPORTS], ids=lambda f: f.name)
def test_every_power_comparison_follows_from_the_committed_episodes(folder):
    """``comparisons.csv`` is what ``navbench report --outcomes outcomes.csv --compare ...``
    computes from the committed per-episode outcomes: every comparison can be checked."""
    from navbench.reporting.comparison_tables import comparisons_csv
    from navbench.reporting.comparisons import compare_pairs
    from navbench.reporting.outcomes import read_outcomes_csv

    committed = pd.read_csv(folder / "comparisons.csv")
    pairs = list(dict.fromkeys(zip(committed["a"], committed["b"], strict=True)))
    assert pairs
    rows = read_outcomes_csv(folder / "outcomes.csv")
    again = pd.read_csv(io.StringIO(comparisons_csv(compare_pairs(rows, pairs, per_task=True))))
    # recorded on another machine: the same rows, labels and counts exactly; the estimates
    # (printed to 4 decimals) within one unit of the last digit, where a last-bit difference of
    # float64 arithmetic on another CPU may round the other way
    assert list(again.columns) == list(committed.columns) and len(again) == len(committed)
    estimates = [c for c in committed.columns if c.endswith(("_value", "_low", "_high"))]
    exact = [c for c in committed.columns if c not in estimates]
    pd.testing.assert_frame_equal(again[exact], committed[exact])
    np.testing.assert_allclose(again[estimates], committed[estimates], rtol=0, atol=1.01e-4)


@pytest.mark.parametrize(("folder", "n_rows"), REPORTS, ids=lambda v: getattr(v, "name", v))
def test_every_power_retention_follows_from_the_committed_episodes(folder, n_rows):
    """``retention.csv`` (each row's drop from its own clean success at 150 obstacles, and the
    ratio) is what the report computes from the committed outcomes."""
    from navbench.reporting.outcomes import read_outcomes_csv
    from navbench.reporting.retention import retention_csv, retention_rows

    committed = pd.read_csv(folder / "retention.csv")
    again = pd.read_csv(
        io.StringIO(retention_csv(retention_rows(read_outcomes_csv(folder / "outcomes.csv"))))
    )
    estimates = [c for c in committed.columns if c.endswith(("_value", "_low", "_high"))]
    exact = [c for c in committed.columns if c not in estimates]
    pd.testing.assert_frame_equal(again[exact], committed[exact])
    np.testing.assert_allclose(again[estimates], committed[estimates], rtol=0, atol=1.01e-4)
    # every trained row and baseline, every condition with a fault or sensor noise (11)
    assert committed.groupby("row").size().eq(11).all() and committed["row"].nunique() == n_rows


def test_the_power_policies_are_the_best_rows_ten_seeds():
    policies = _committed_policies(POWER / "policies")
    assert policies and all(len(files) == 10 for files in policies.values())


def test_a_new_evaluation_of_a_committed_policy_shows_the_new_metrics(tmp_path):
    """A navbench 0.1 policy file, evaluated today, gets the field's metrics too."""
    from tests.conftest import invoke_ok

    policy = PAPER / "policies" / "td3_seed0.pt"
    out = tmp_path / "eval"
    shown = invoke_ok(
        "evaluate", policy, "--episodes", "20", "--obstacles", "100", "--runs", tmp_path / "r",
        "--out", out,
    )  # fmt: skip
    for title in ("sSPL", "BARN", "jerk v", "Δcmd"):
        assert title in shown, title
    summary = pd.read_csv(out / "summary.csv").iloc[0]
    assert 0.0 < summary["soft_spl"] <= 1.0 and 0.0 < summary["barn_score"] <= 0.25
    assert 0.0 < summary["path_efficiency"] <= 1.0 and summary["speed_jerk_mps3"] >= 0.0


def test_the_holm_corrected_family_follows_from_the_committed_comparisons(tmp_path):
    """``power/holm.md`` is what ``python examples/paper/holm.py`` makes of the committed
    comparisons: the docs' corrected p-values can be checked, and a regenerated report that
    changes them shows here."""
    import runpy

    script = runpy.run_path(str(PAPER / "holm.py"))
    tests = script["family"]()
    assert set(tests.test) == {"difference", "drop difference"}
    assert not tests.a.str.contains("preset").any() and (tests.scope != "clean").any()
    assert (POWER / "holm.md").read_text() == script["holm_markdown"]()
