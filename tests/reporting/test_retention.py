"""Robustness as retention: a row's drop from its own clean success, and two rows' drops
compared on the same scenarios."""

import pytest

from navbench.reporting.comparisons import compare
from navbench.reporting.outcomes import RowOutcomes
from navbench.reporting.retention import has_reference, reference, retention, retention_rows

CLEAN, NOISY = (150, "none", 0.0, 0.0), (150, "none", 0.0, 0.1)
RUNAWAY = (150, "runaway", 0.1, 0.0)


def _codes(successes, episodes=1000):
    return "S" * successes + "C" * (episodes - successes)


def _row(label, clean, noisy, first=1_000_000_000):
    """A row whose seeds succeed on the first ``clean[i]`` scenarios clean and the first
    ``noisy[i]`` with sensor noise (so under noise a seed solves a subset of its clean ones)."""
    row = RowOutcomes(label, "td3", "td3", 0.0, "s")
    for cond, counts in ((CLEAN, clean), (NOISY, noisy)):
        row.conditions[cond] = {str(i): _codes(n) for i, n in enumerate(counts)}
        row.first[cond] = first
    return row


def test_the_drop_and_ratio_are_of_the_same_agents_on_the_same_scenarios():
    row = _row("a", [800, 820, 780], [600, 620, 580])
    r = retention(row, NOISY)
    assert (r.clean.value, r.under.value) == (pytest.approx(80.0), pytest.approx(60.0))
    assert r.drop.value == pytest.approx(20.0)
    assert r.ratio.value == pytest.approx(0.75)
    # paired on scenarios, only the 200 scenarios lost per seed vary: +-2.5 points, where two
    # independent 1 000-episode rates would give +-3.9
    assert 17.5 < r.drop.low < 20.0 < r.drop.high < 22.5
    assert r.ratio.low < 0.75 < r.ratio.high


def test_a_condition_is_retained_against_the_clean_one_at_its_place_on_the_same_scenarios():
    row = _row("a", [800], [600])
    assert reference(RUNAWAY) == CLEAN
    assert has_reference(row, NOISY) and not has_reference(row, CLEAN)
    shifted = _row("b", [800], [600])
    shifted.first[NOISY] = 2_000_000_000  # other scenarios: no pairing, no retention
    assert not has_reference(shifted, NOISY)
    assert [r.condition for r in retention_rows([row, shifted])] == [NOISY]


def test_comparisons_under_noise_compare_the_drops_and_the_clean_scope_does_not():
    a = _row("a", [800, 810, 790, 805, 795], [700, 712, 690, 705, 693])  # drops 10 points
    b = _row("b", [900, 910, 890, 905, 895], [700, 708, 690, 705, 697])  # drops 20 points
    noisy = compare(a, b, [NOISY], "sensor noise")
    assert noisy.difference.value == pytest.approx(0.0)
    assert noisy.drop_difference.value == pytest.approx(-10.0)
    assert noisy.drop_difference.high < 0.0 and noisy.drop_tests_agree is True
    assert noisy.drop_welch.value == pytest.approx(-10.0)
    clean = compare(a, b, [CLEAN], "clean")
    assert clean.drop_difference is None and clean.drop_tests_agree is None
    assert clean.difference.value == pytest.approx(-10.0)
    assert clean.p_permutation == pytest.approx(2 / 252)  # the two extreme splits of 10 seeds


def test_a_seed_evaluated_under_noise_but_not_clean_gives_no_drop_and_no_error():
    a = _row("a", [800, 810], [700, 712])
    a.conditions[NOISY]["2"] = _codes(690)  # seed 2: under noise only
    b = _row("b", [900, 910, 890], [700, 708, 690])
    noisy = compare(a, b, [NOISY], "sensor noise")
    assert (noisy.seeds_a, noisy.seeds_b) == (3, 3) and noisy.drop_difference is None
    assert retention(a, NOISY).seeds == 2  # its retention is of the seeds evaluated in both
