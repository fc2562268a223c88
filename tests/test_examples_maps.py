"""The committed map results (examples/maps/results/): the policies of SAC and TD3 trained on
the depot and on the Willow office load and still score as the report says, on fresh
scenarios of both maps (the one each trained on and the one it never saw)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from navbench import load_policy
from navbench.evaluation.episodes import evaluation_seeds, run_episodes, success_rate

RESULTS = Path(__file__).resolve().parents[1] / "examples" / "maps" / "results"
# scenarios used by no training, validation or evaluation run (those start at 1e9 and 2e9)
FRESH_SEED_BASE = 3_000_000_000
EPISODES = 60
ROWS = ("sac-depot-train", "td3-depot-train", "sac-willow-train", "td3-willow-train")


@pytest.mark.parametrize("place", ["depot", "willow"])
@pytest.mark.parametrize("row", ROWS)
def test_committed_map_policies_match_the_committed_table(row, place):
    tables = pd.read_csv(RESULTS / "tables.csv")
    cell = tables[
        (tables["table"] == "table2_success") & (tables["run"] == row) & (tables["column"] == place)
    ].iloc[0]
    policies = sorted((RESULTS / "policies" / row).glob("*_seed*.pt"))
    assert len(policies) == 5
    seeds = evaluation_seeds(EPISODES, FRESH_SEED_BASE)
    params = {"map": place}
    rates = [
        100 * success_rate(run_episodes(load_policy(p), seeds, params, "navbench/IndoorNavMap-v0"))
        for p in policies
    ]
    fresh = float(np.mean(rates))
    # the table's interval widened by the sampling error of these fresh episodes (99 %)
    p = min(max(fresh / 100, 0.01), 0.99)
    margin = 100 * 2.576 * np.sqrt(p * (1 - p) / (EPISODES * len(rates)))
    assert cell["low"] - margin <= fresh <= cell["high"] + margin, (fresh, dict(cell))
