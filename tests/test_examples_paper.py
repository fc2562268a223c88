"""The committed reproduction (examples/paper/): its policies load and still score as its
report says, on 100 fresh scenarios per policy at 100 obstacles."""

from __future__ import annotations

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


def _committed_policies() -> dict[str, list[Path]]:
    by_name: dict[str, list[Path]] = {}
    for path in sorted((PAPER / "policies").glob("*_seed*.pt")):
        by_name.setdefault(path.stem.rsplit("_seed", 1)[0], []).append(path)
    return by_name


def test_every_trained_row_of_the_report_has_its_policies():
    tables = pd.read_csv(PAPER / "report" / "tables.csv")
    trained = {run.removesuffix("-train") for run in tables["run"] if run.endswith("-train")}
    policies = _committed_policies()
    assert trained and trained == set(policies)
    assert all(len(files) >= 3 for files in policies.values())  # three seeds or more


@pytest.mark.parametrize("name", sorted(_committed_policies()))
def test_committed_policies_match_the_committed_table(name):
    tables = pd.read_csv(PAPER / "report" / "tables.csv")
    cell = tables[
        (tables["table"] == "table2_success")
        & (tables["run"] == f"{name}-train")
        & (tables["column"] == "100 obstacles")
    ].iloc[0]
    seeds = evaluation_seeds(EPISODES, FRESH_SEED_BASE)
    rates = []
    for path in _committed_policies()[name]:
        policy = load_policy(path)
        results = run_episodes(policy, seeds, {"n_obstacles": 100})
        rates.append(100 * success_rate(results))
    fresh = float(np.mean(rates))
    # the table's interval (over seeds and its 1 000 episodes per seed), widened by the
    # sampling error of these fresh episodes (99 %, binomial)
    p = min(max(fresh / 100, 0.01), 0.99)
    margin = 100 * 2.576 * np.sqrt(p * (1 - p) / (EPISODES * len(rates)))
    assert cell["low"] - margin <= fresh <= cell["high"] + margin, (fresh, dict(cell))
