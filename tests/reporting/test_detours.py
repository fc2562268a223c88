"""Success by detour: scenarios classed by their shortest path over the straight line, each
row's success counted over the same scenarios of each class."""

import math

import numpy as np
import pytest

from navbench.evaluation.conditions import Condition
from navbench.reporting.detours import detour_class, detour_table
from navbench.reporting.outcomes import RowOutcomes


def test_a_ratio_falls_in_the_class_whose_lower_bound_it_reaches():
    ratios = np.array([1.0, 1.0999, 1.1, 1.4999, 1.5, 7.0, math.inf, math.nan])
    assert detour_class(ratios).tolist() == [0, 0, 1, 1, 2, 2, -1, -1]


def _row(label, codes_by_seed, ratios, noisy_codes=None):
    row = RowOutcomes(label, "sac", "sac", 0.0, "")
    clean = Condition(0, "none", 0.0, 0.0, "willow")
    for seed, codes in codes_by_seed.items():
        row.add(clean, seed, codes, 1_000_000_000)
    row.detours[clean] = np.array(ratios)
    if noisy_codes is not None:
        noisy = Condition(0, "none", 0.0, 0.1, "willow")
        row.add(noisy, "0", noisy_codes, 1_000_000_000)
        row.detours[noisy] = np.array(ratios)
    return row


def test_each_class_counts_the_seeds_successes_over_its_own_scenarios():
    ratios = [1.0, 1.05, 1.2, 1.3, 2.0, math.inf]  # two direct, two around, one detour, unsolved
    row = _row("sac-train", {"0": "SSSCTT", "1": "SCSTTT"}, ratios, noisy_codes="TTTTTT")
    table = detour_table([row])
    assert table.columns == ["willow, path/line < 1.1", "willow, 1.1-1.5", "willow, >= 1.5"]
    direct, around, detour = (table.cells["sac-train"][c] for c in table.columns)
    assert direct.mean == pytest.approx(75.0) and direct.episodes == 4 and direct.seeds == 2
    assert around.mean == pytest.approx(50.0) and around.episodes == 4
    assert detour.mean == pytest.approx(0.0) and detour.episodes == 2  # the unsolved one is out
    assert detour.high > 0.0  # every seed at 0 %: a binomial bound, not a zero-width interval


def test_rows_without_shortest_paths_are_left_out():
    planned = _row("oracle-evaluate", {"-": "SSS"}, [1.0, 1.2, 1.6])
    unplanned = RowOutcomes("reactive-evaluate", "reactive", "reactive", 0.0, "")
    unplanned.add(Condition(0, "none", 0.0, 0.0, "willow"), "-", "SCS", 1_000_000_000)
    table = detour_table([planned, unplanned])
    assert list(table.cells) == ["oracle-evaluate"]
    assert all(cell.mean == 100.0 for cell in table.cells["oracle-evaluate"].values())
