"""comparisons.md and comparisons.csv: the second test's columns and the disagreement mark."""

import io

import pandas as pd

from navbench.reporting.bootstrap import Estimate
from navbench.reporting.comparison_tables import DISAGREE, comparisons_csv, comparisons_markdown
from navbench.reporting.comparisons import Comparison

RUNAWAY = (150, "runaway", 0.1, 0.0)


def _comparison(welch, p, seeds=10):
    e = Estimate(50.0, 40.0, 60.0)
    return Comparison(
        "a", "b", "runaway", (RUNAWAY,), seeds, seeds, 1000,
        Estimate(-4.7, -9.3, -0.6), Estimate(0.27, 0.1, 0.5), e, e,
        welch=welch, p_permutation=p,
        drop_difference=Estimate(-2.7, -4.8, -0.7), drop_welch=Estimate(-2.7, -5.0, -0.4),
        drop_p=0.013,
    )  # fmt: skip


def test_a_comparison_the_second_test_cannot_tell_from_zero_is_marked():
    marked = _comparison(Estimate(-4.7, -9.9, 0.5), 0.055)
    agreed = _comparison(Estimate(-4.7, -9.0, -0.4), 0.01)
    text = comparisons_markdown([marked])
    assert f"| -4.7 [-9.3, -0.6] {DISAGREE} | -4.7 [-9.9, 0.5] | 0.055 |" in text
    assert "| -2.7 [-4.8, -0.7] | -2.7 [-5.0, -0.4] | 0.013 |" in text  # the drops agree
    assert DISAGREE not in comparisons_markdown([agreed]).split("|---|")[-1]
    frame = pd.read_csv(io.StringIO(comparisons_csv([marked, agreed])))
    assert frame["tests_agree"].tolist() == [0, 1]
    assert frame["welch_pp_high"].tolist() == [0.5, -0.4]
    assert frame["drop_tests_agree"].tolist() == [1, 1]


def test_without_a_second_test_the_cells_say_so():
    c = _comparison(None, None)
    assert c.tests_agree is None
    assert "| -4.7 [-9.3, -0.6] | - | - |" in comparisons_markdown([c])
    frame = pd.read_csv(io.StringIO(comparisons_csv([c])))
    assert frame["tests_agree"].isna().all() and frame["welch_pp_value"].isna().all()


def test_a_p_value_the_seeds_keep_above_the_level_says_its_least():
    """Seen in a walk: with 2 seeds a side the permutation p can never be under 0.05 (at least
    1/3) and the report printed 0.667 as if it could have been."""
    few = comparisons_markdown([_comparison(Estimate(-4.7, -9.9, 0.5), 0.667, seeds=2)])
    assert "| 0.667 (never below 0.333 with 2 and 2 seeds) |" in few
    assert "never below" not in comparisons_markdown([_comparison(None, 0.055)])  # 10 a side
