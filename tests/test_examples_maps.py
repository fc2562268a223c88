"""The committed map results (examples/maps/results/): the five SAC policies trained on the depot
load and still score as the report says, on fresh scenarios of the depot and of the Willow
office they never trained on."""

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


@pytest.mark.parametrize("place", ["depot", "willow"])
def test_committed_map_policies_match_the_committed_table(place):
    tables = pd.read_csv(RESULTS / "tables.csv")
    cell = tables[
        (tables["table"] == "table2_success")
        & (tables["run"] == "sac-train")
        & (tables["column"] == place)
    ].iloc[0]
    policies = sorted((RESULTS / "policies").glob("sac_seed*.pt"))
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
