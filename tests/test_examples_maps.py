"""The committed map results (examples/maps/results/, results-people/, results-ray-noise/): the
policies of SAC and TD3 trained on the depot and on the Willow office, without and with people,
load and still score as the report says, on fresh scenarios of both maps (the one each trained
on and the one it never saw); and those of SAC, TD3 and their DL-* versions trained in the
office with people, on fresh scenarios of the office."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from navbench import load_policy
from navbench.evaluation.episodes import evaluation_seeds, run_episodes, success_rate

pytestmark = pytest.mark.results
MAPS = Path(__file__).resolve().parents[1] / "examples" / "maps"
# scenarios used by no training, validation or evaluation run (those start at 1e9 and 2e9)
FRESH_SEED_BASE = 3_000_000_000
EPISODES = 60
#: (results folder, report row, the world's parameters besides the map)
ROWS = [
    ("results", "sac-depot-train", {}),
    ("results", "td3-depot-train", {}),
    ("results", "sac-willow-train", {}),
    ("results", "td3-willow-train", {}),
    ("results-people", "sac-depot-people-train", {"n_pedestrians": 4}),
    ("results-people", "td3-depot-people-train", {"n_pedestrians": 4}),
    ("results-people", "sac-willow-people-train", {"n_pedestrians": 4}),
    ("results-people", "td3-willow-people-train", {"n_pedestrians": 4}),
]
#: The paper's question in the office (trained and evaluated there only, with 4 people)
OFFICE_ROWS = [
    ("results-ray-noise", row, {"n_pedestrians": 4})
    for row in (
        "sac-willow-people-train",
        "dl-sac-noise0.02-rays-clipped-willow-people-train",
        "td3-willow-people-train",
        "dl-td3-noise0.02-rays-clipped-willow-people-train",
    )
]
CASES = [(*r, place) for r in ROWS for place in ("depot", "willow")]
CASES += [(*r, "willow") for r in OFFICE_ROWS]


@pytest.mark.parametrize(("folder", "row", "world", "place"), CASES)
def test_committed_map_policies_match_the_committed_table(folder, row, world, place):
    results = MAPS / folder
    tables = pd.read_csv(results / "tables.csv")
    cell = tables[
        (tables["table"] == "table2_success") & (tables["run"] == row) & (tables["column"] == place)
    ].iloc[0]
    policies = sorted((results / "policies" / row).glob("*_seed*.pt"))
    assert len(policies) == 5
    seeds = evaluation_seeds(EPISODES, FRESH_SEED_BASE)
    params = {"map": place, **world}
    rates = [
        100 * success_rate(run_episodes(load_policy(p), seeds, params, "navbench/IndoorNavMap-v0"))
        for p in policies
    ]
    fresh = float(np.mean(rates))
    # the table's interval widened by the sampling error of these fresh episodes (99 %)
    p = min(max(fresh / 100, 0.01), 0.99)
    margin = 100 * 2.576 * np.sqrt(p * (1 - p) / (EPISODES * len(rates)))
    assert cell["low"] - margin <= fresh <= cell["high"] + margin, (fresh, dict(cell))
