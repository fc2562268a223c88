"""Paired comparisons: the difference, probability of improvement and IQM, and their intervals."""

import numpy as np
import pytest

from navbench.reporting.comparisons import (
    compare,
    compare_pairs,
    mean_success,
    performance_profile,
    scope_of,
    shared_tasks,
)
from navbench.reporting.outcomes import RowOutcomes

CLEAN = (150, "none", 0.0, 0.0)


def _row(label, per_seed, cond=CLEAN, first=1_000_000_000, noise=0.0, setup="s"):
    """A row whose seeds' outcomes are ``per_seed`` (strings of S / C / T) in ``cond``."""
    row = RowOutcomes(label, "td3", "td3", noise, setup)
    row.conditions[cond] = {str(i): codes for i, codes in enumerate(per_seed)}
    row.first[cond] = first
    return row


def _codes(successes, episodes=1000, offset=0):
    """Outcomes with successes on ``successes`` scenarios starting at ``offset``."""
    return "".join("S" if offset <= i < offset + successes else "C" for i in range(episodes))


def test_a_row_against_itself_differs_by_nothing_and_improves_half_the_time():
    row = _row("a", [_codes(600), _codes(700, offset=100), _codes(500)])
    same = compare(row, _row("b", list(row.conditions[CLEAN].values())), [CLEAN], "clean")
    assert same.difference.value == 0.0
    assert same.difference.low < 0.0 < same.difference.high
    assert same.improvement.value == pytest.approx(0.5)
    assert same.iqm_a.value == same.iqm_b.value


def test_the_pairing_on_shared_scenarios_narrows_the_interval():
    # A solves B's 500 scenarios and 50 more: 5 points better on every seed. Unpaired, two
    # 50 % rates over 1 000 episodes would give +-4.4 points; paired, only the 50 discordant
    # scenarios vary: +-1.4 points.
    b = _row("b", [_codes(500)] * 4)
    a = _row("a", [_codes(550)] * 4)
    c = compare(a, b, [CLEAN], "clean")
    assert c.difference.value == pytest.approx(5.0)
    assert 3.0 < c.difference.low < 5.0 < c.difference.high < 7.0
    assert c.improvement.value == 1.0
    assert (c.iqm_a.value, c.iqm_b.value) == (pytest.approx(55.0), pytest.approx(50.0))


def test_probability_of_improvement_counts_ties_half_as_rliable_does():
    # seeds of A at 90 % and 80 %, of B at 80 % and 70 %: of the four pairs, three are wins
    # and one a tie, so P(A > B) = 3.5 / 4
    a = _row("a", [_codes(9, 10), _codes(8, 10)])
    b = _row("b", [_codes(8, 10), _codes(7, 10)])
    assert compare(a, b, [CLEAN], "clean").improvement.value == pytest.approx(0.875)


def test_the_interquartile_mean_drops_the_outer_quarters_of_the_seeds():
    rates = [0, 10, 50, 60, 70, 80, 95, 100]  # the middle four: 50, 60, 70, 80
    row = _row("a", [_codes(r, 100) for r in rates])
    c = compare(row, row, [CLEAN], "clean")
    assert c.iqm_a.value == pytest.approx(65.0)
    assert c.iqm_a.low < 65.0 < c.iqm_a.high


def test_an_iqm_of_seeds_all_at_100_or_0_has_the_pooled_wilson_interval():
    """A one-seed baseline at 100 % showed IQM 100.0 [100.0, 100.0] (a walk): as Table 2's
    cell, the Wilson interval of its episodes instead."""
    from navbench.evaluation.stats import wilson_interval

    perfect, none = _row("reactive", [_codes(10, 10)]), _row("td3", [_codes(0, 10)] * 3)
    c = compare(perfect, none, [CLEAN], "clean")
    assert (c.iqm_a.low, c.iqm_a.high) == tuple(100 * b for b in wilson_interval(10, 10))
    assert (c.iqm_b.low, c.iqm_b.high) == tuple(100 * b for b in wilson_interval(0, 30))
    assert c.iqm_a.low < 100.0 and c.iqm_b.high > 0.0
    # a trimmed seed that differs is not "every episode alike": its interval holds the IQM
    mixed = _row("m", [_codes(10, 10)] * 19 + [_codes(0, 10)])
    iqm = compare(mixed, none, [CLEAN], "clean").iqm_a
    assert iqm.low <= iqm.value <= iqm.high


def _two_tasks():
    """Two clean tasks; one seed each of A (90 % then 40 %) and B (80 % then 60 %)."""
    tasks = [(100, "none", 0.0, 0.0), (200, "none", 0.0, 0.0)]
    a, b = _row("a", [_codes(90, 100)], tasks[0]), _row("b", [_codes(80, 100)], tasks[0])
    for row, rate in ((a, 40), (b, 60)):
        row.conditions[tasks[1]] = {"0": _codes(rate, 100)}
        row.first[tasks[1]] = 1_000_000_000
    return tasks, a, b


def test_the_statistics_average_over_the_tasks_of_a_scope():
    tasks, a, b = _two_tasks()
    c = compare(a, b, tasks, "clean")
    assert c.difference.value == pytest.approx((10 - 20) / 2)
    assert c.improvement.value == pytest.approx((1.0 + 0.0) / 2)


def test_per_task_comparisons_follow_their_scope_and_average_to_it():
    tasks, a, b = _two_tasks()
    found = compare_pairs([a, b], [("a", "b")], replicates=50, per_task=True)
    assert [(c.level, c.tasks) for c in found] == [
        ("scope", tuple(tasks)),
        ("task", (tasks[0],)),
        ("task", (tasks[1],)),
    ]
    assert [c.difference.value for c in found] == pytest.approx([-5.0, 10.0, -20.0])
    assert [c.level for c in compare_pairs([a, b], [("a", "b")], replicates=50)] == ["scope"]
    a.conditions[tasks[0]]["1"] = _codes(10, 100)  # a seed of A in one task only
    found = compare_pairs([a, b], [("a", "b")], replicates=50, per_task=True)
    assert [c.seeds_a for c in found] == [1, 1, 1]  # a task is compared on its scope's seeds
    assert found[1].difference.value == pytest.approx(10.0)
    one = _row("a", [_codes(9, 10)]), _row("b", [_codes(8, 10)])  # one task: no repeat
    assert len(compare_pairs(one, [("a", "b")], replicates=50, per_task=True)) == 1


def test_scopes_and_shared_tasks_need_the_same_scenarios():
    assert [scope_of(c) for c in [CLEAN, (150, "runaway", 0.1, 0.0), (150, "none", 0.0, 0.1)]] == [
        "clean",
        "runaway",
        "sensor noise",
    ]
    assert scope_of((150, "delay", 0.0, 0.0)) == "clean"  # a fault that never fires
    a = _row("a", [_codes(5, 10)])
    assert shared_tasks(a, _row("b", [_codes(5, 10)]), "clean") == [CLEAN]
    assert shared_tasks(a, _row("b", [_codes(5, 10)], first=7), "clean") == []
    assert shared_tasks(a, _row("b", [_codes(5, 20)]), "clean") == []


def test_compare_pairs_names_an_unknown_row_and_skips_scopes_not_shared():
    a, b = _row("a", [_codes(5, 10)]), _row("b", [_codes(4, 10)])
    assert [c.scope for c in compare_pairs([a, b], [("a", "b")], replicates=50)] == ["clean"]
    with pytest.raises(ValueError, match=r"--compare: no evaluated row .c. \(rows: a, b\)"):
        compare_pairs([a, b], [("a", "c")])


def test_a_mean_and_a_profile_come_with_intervals():
    row = _row("a", [_codes(r, 200) for r in (100, 120, 160, 180)])
    cell = mean_success(row, CLEAN)
    assert cell.value == pytest.approx(70.0)
    assert cell.low < 70.0 < cell.high
    levels = np.array([0.0, 0.55, 0.85, 0.95])
    point, low, high = performance_profile(row, CLEAN, levels)
    assert list(point) == [1.0, 0.75, 0.25, 0.0]  # seeds at 50, 60, 80 and 90 %
    assert np.all(low <= point) and np.all(point <= high)


def test_probability_of_improvement_and_iqm_agree_with_rliable():
    from rliable import metrics

    rng = np.random.default_rng(7)
    tasks = [(100, "none", 0.0, 0.0), (150, "none", 0.0, 0.0), (200, "none", 0.0, 0.0)]
    a, b = RowOutcomes("a", "td3", "td3", 0.0, "s"), RowOutcomes("b", "td3", "td3", 0.0, "s")
    for row, seeds, level in ((a, 10, 0.8), (b, 7, 0.7)):
        for cond in tasks:
            row.conditions[cond] = {
                str(k): "".join(np.where(rng.uniform(size=50) < level, "S", "T"))
                for k in range(seeds)
            }
            row.first[cond] = 1_000_000_000
    scores_a = np.stack([a.success(c).mean(axis=1) for c in tasks], axis=1)  # seeds x tasks
    scores_b = np.stack([b.success(c).mean(axis=1) for c in tasks], axis=1)
    c = compare(a, b, tasks, "clean", replicates=50)
    assert c.improvement.value == pytest.approx(
        metrics.probability_of_improvement(scores_a, scores_b)
    )
    assert c.iqm_a.value == pytest.approx(100 * metrics.aggregate_iqm(scores_a))
    assert c.iqm_b.value == pytest.approx(100 * metrics.aggregate_iqm(scores_b))


def test_one_seed_draw_serves_every_task_of_a_scope():
    # A's seed 0 solves everything and its seed 1 nothing, at each of four obstacle counts; B
    # is at 50 % everywhere. One agent plays every task, so a replicate that draws seed 1
    # twice is 50 points behind on all four at once: the interval must reach about -50. (Seeds
    # drawn afresh per task would average that away, to about +-35.)
    tasks = [(n, "none", 0.0, 0.0) for n in (100, 125, 150, 200)]
    a, b = RowOutcomes("a", "td3", "td3", 0.0, "s"), RowOutcomes("b", "td3", "td3", 0.0, "s")
    for cond in tasks:
        a.conditions[cond] = {"0": _codes(100, 100), "1": _codes(0, 100)}
        b.conditions[cond] = {"0": _codes(50, 100), "1": _codes(50, 100)}
        a.first[cond] = b.first[cond] = 1_000_000_000
    c = compare(a, b, tasks, "clean")
    assert c.difference.value == pytest.approx(0.0)
    assert c.difference.low <= -45.0 and c.difference.high >= 45.0


def test_only_seeds_evaluated_in_every_task_are_compared_and_ragged_seeds_are_not_shared():
    tasks = [(100, "none", 0.0, 0.0), (200, "none", 0.0, 0.0)]
    a = _row("a", [_codes(5, 10), _codes(6, 10)], tasks[0])
    a.conditions[tasks[1]] = {"0": _codes(4, 10)}  # seed 1 not evaluated at 200
    a.first[tasks[1]] = 1_000_000_000
    b = _row("b", [_codes(5, 10)], tasks[0])
    b.conditions[tasks[1]] = {"0": _codes(5, 10)}
    b.first[tasks[1]] = 1_000_000_000
    c = compare(a, b, tasks, "clean", replicates=50)
    assert (c.seeds_a, c.seeds_b) == (1, 1)
    ragged = _row("r", [_codes(5, 10), _codes(5, 12)])
    assert shared_tasks(ragged, _row("b", [_codes(5, 10)]), "clean") == []


def test_a_pair_is_read_against_the_rows_so_labels_may_hold_colons():
    from navbench.reporting.comparisons import parse_pair

    labels = ["td3-train", "my_agents:policy", "ddpg-train"]
    assert parse_pair("my_agents:policy:td3-train", labels) == ("my_agents:policy", "td3-train")
    assert parse_pair("td3-train:ddpg-train", labels) == ("td3-train", "ddpg-train")
    with pytest.raises(ValueError, match=r"--compare: no evaluated row 'sac-train'"):
        parse_pair("sac-train:td3-train", labels)
    with pytest.raises(ValueError, match=r"compares row 'td3-train' with itself; give two rows"):
        parse_pair("td3-train:td3-train", labels)  # a walk got a difference of 0.0 [-10, 9]


def test_a_pair_that_shares_no_condition_is_named():
    a = _row("a", [_codes(5, 10)])
    b = _row("b", [_codes(5, 10)], cond=(200, "none", 0.0, 0.0))
    with pytest.raises(ValueError, match=r"--compare: a:b: no condition both were evaluated in"):
        compare_pairs([a, b], [("a", "b")])


def test_probability_of_improvement_needs_three_seeds_a_side():
    """Seen: ``P(A > B) 1.00 [1.00, 1.00]`` with 2 seeds a side, a certainty the data cannot
    give (two agents a side make four pairs)."""
    import io

    import pandas as pd

    from navbench.reporting.comparison_tables import comparisons_csv, comparisons_markdown

    two = compare_pairs(
        [_row("a", [_codes(9, 10)] * 2), _row("b", [_codes(2, 10)] * 2)], [("a", "b")], 50
    )
    three = compare_pairs(
        [_row("a", [_codes(9, 10)] * 3), _row("b", [_codes(2, 10)] * 3)], [("a", "b")], 50
    )
    assert "| not estimated (needs 3 seeds a side) |" in comparisons_markdown(two)
    assert "| 1.00 [1.00, 1.00] |" in comparisons_markdown(three)
    frame = pd.read_csv(io.StringIO(comparisons_csv(two + three)))
    assert frame["p_improvement_value"].isna().tolist() == [True, False]
    assert frame["difference_pp_value"].notna().all()


def test_rows_with_other_episode_counts_are_compared_on_the_scenarios_both_played():
    """Seen: 60 episodes against 100 from the same first scenario were 'not shared', so the
    pair could not be compared; now the first 60 are, and the comparison says so."""
    from navbench.reporting.comparison_tables import comparisons_markdown

    a = _row("a", [_codes(30, 60)] * 3)
    b = _row("b", [_codes(20, 100)] * 3)
    (c,) = compare_pairs([a, b], [("a", "b")], replicates=50)
    assert c.episodes == 60 and c.difference.value == pytest.approx(100 * (30 - 20) / 60)
    assert c.notes == ("150 obst.: compared on the 60 scenarios both played (a played 60, b 100)",)
    assert "- a against b, clean: 150 obst.: compared on the 60 scenarios" in comparisons_markdown(
        [c]
    )


def test_a_task_left_out_of_a_comparison_is_named():
    tasks = [(100, "none", 0.0, 0.0), (200, "none", 0.0, 0.0), (300, "none", 0.0, 0.0)]
    a = _row("a", [_codes(5, 10)] * 3, tasks[0])
    b = _row("b", [_codes(4, 10)] * 3, tasks[0])
    a.add(tasks[1], "0", _codes(5, 10), 7)  # other scenarios than b's
    b.add(tasks[1], "0", _codes(5, 10), 1_000_000_000)
    for seed, n in (("0", 10), ("1", 12)):  # a's seeds played different counts
        a.add(tasks[2], seed, _codes(5, n), 1_000_000_000)
    b.add(tasks[2], "0", _codes(5, 10), 1_000_000_000)
    (c,) = compare_pairs([a, b], [("a", "b")], replicates=50)
    assert c.tasks == (tasks[0],)
    assert c.notes == (
        "200 obst.: left out: no scenario in common (a played 7 on, b 1000000000 on)",
        "300 obst.: left out: the seeds of a played different scenario counts",
    )


def test_a_pair_may_name_rows_without_what_tells_them_apart():
    from navbench.reporting.comparisons import parse_pair

    labels = ["dl-ddpg-train (episodes 300)", "ddpg-train", "td3 (lr 1) [ab12cd34]", "td3 (lr 2)"]
    assert parse_pair("dl-ddpg-train:ddpg-train", labels) == (labels[0], "ddpg-train")
    assert parse_pair("ddpg-train:td3 (lr 2)", labels) == ("ddpg-train", "td3 (lr 2)")
    with pytest.raises(ValueError, match=r"'td3' names 2 rows \(td3 \(lr 1\) \[ab12cd34\]; td3"):
        parse_pair("td3:ddpg-train", labels)


def test_a_scope_none_of_whose_tasks_pair_is_named_and_task_rows_carry_their_notes():
    """Review: a runaway task played on other scenarios vanished with its whole scope, and the
    task-level rows of a cut task had no note."""
    runaway = (150, "runaway", 0.1, 0.0)
    tasks = [CLEAN, (200, "none", 0.0, 0.0)]
    a = _row("a", [_codes(5, 10)] * 3)
    b = _row("b", [_codes(4, 20)] * 3)
    for seed in "012":
        a.add(tasks[1], seed, _codes(5, 10), 1_000_000_000)
        b.add(tasks[1], seed, _codes(5, 10), 1_000_000_000)
        a.add(runaway, seed, _codes(5, 10), 1_000_000_000)
        b.add(runaway, seed, _codes(5, 10), 5)
    found = compare_pairs([a, b], [("a", "b")], replicates=20, per_task=True)
    assert [(c.scope, c.level) for c in found] == [
        ("clean", "scope"),
        ("clean", "task"),
        ("clean", "task"),
    ]
    cut = "150 obst.: compared on the 10 scenarios both played (a played 10, b 20)"
    assert found[0].notes == (
        cut,
        "runaway: 150 obst., runaway 0.1: left out: no scenario in common (a played 1000000000 "
        "on, b 5 on)",
    )
    assert found[1].notes == (cut,) and found[2].notes == ()


def test_an_ambiguous_split_does_not_hide_one_that_resolves():
    from navbench.reporting.comparisons import parse_pair

    labels = ["td3 (lr 1)", "td3 (lr 2)", "td3:x"]
    assert parse_pair("td3:x:td3 (lr 1)", labels) == ("td3:x", "td3 (lr 1)")
