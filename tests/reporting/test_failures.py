"""The SPL and failures table: means over seeds with intervals, per clean obstacle count."""

import pytest

from navbench.reporting.failures import failures_table, mean_cell
from navbench.reporting.tables import ReportRow, SeedResult


def _seed(k, spl, collision, timeout):
    stats = {
        "success_rate": 1 - collision - timeout,
        "spl": spl,
        "collision_rate": collision,
        "timeout_rate": timeout,
        "episodes": 1000.0,
    }
    return SeedResult(f"s{k}", str(k), stats)


def test_failures_split_into_collisions_and_time_outs_per_obstacle_count():
    row = ReportRow("td3-train", "td3", "p", "train")
    row.conditions[(200, "none", 0.0, 0.0)] = [_seed(0, 0.7, 0.05, 0.10), _seed(1, 0.8, 0.03, 0.02)]
    row.conditions[(150, "runaway", 0.1, 0.0)] = [_seed(0, 0.1, 0.5, 0.4)]  # not clean
    table = failures_table([row])
    assert table.columns == ["SPL at 200", "collision % at 200", "time-out % at 200"]
    cells = table.cells["td3-train"]
    assert cells["SPL at 200"].mean == pytest.approx(0.75)
    assert cells["collision % at 200"].mean == pytest.approx(4.0)
    assert cells["time-out % at 200"].mean == pytest.approx(6.0)
    timeouts = cells["time-out % at 200"]
    # two levels, as the success rate's (seeds, then each one's 1 000 episodes): wider than
    # the seeds' own 2 % and 10 %, which the bootstrap across seeds alone could not leave
    assert 0.0 < timeouts.low < 2.0 and 10.0 < timeouts.high < 12.0
    assert (timeouts.seeds, timeouts.episodes) == (2, 2000)
    assert not table.with_paper


def test_a_statistic_no_seed_has_gives_no_cell():
    assert mean_cell([SeedResult("s", "0", {"episodes": 5.0})], "spl", 1.0, 0) is None


def test_one_seed_gets_wilsons_interval_for_a_rate_and_none_for_spl():
    """A baseline is one run: its collision rate's interval comes from its 1 000 episodes
    (it was a zero-width interval across one seed), its SPL has none to give."""
    collision = mean_cell([_seed(0, 0.86, 0.027, 0.0)], "collision_rate", 100.0, 0)
    assert collision.mean == pytest.approx(2.7)
    assert 1.8 < collision.low < 2.7 < collision.high < 3.9  # Wilson, 27 of 1 000
    spl = mean_cell([_seed(0, 0.86, 0.027, 0.0)], "spl", 1.0, 0)
    assert spl.mean == pytest.approx(0.86) and spl.low != spl.low and spl.high != spl.high


def test_a_missing_interval_is_written_as_none_not_as_a_number():
    from navbench.reporting.report import to_csv, to_markdown

    row = ReportRow("oracle-evaluate", "oracle", "p", "baseline")
    row.conditions[(200, "none", 0.0, 0.0)] = [_seed(0, 0.86, 0.027, 0.0)]
    table = failures_table([row])
    assert "| oracle-evaluate | 0.86 [no interval]; 1, 1000 | 2.7 [1.9, 3.9]; 1, 1000" in (
        to_markdown([table], [])
    )
    spl = next(line for line in to_csv([table]).splitlines() if "SPL at 200" in line)
    assert ",0.8600,,," in spl and "nan" not in spl


def test_seeds_that_agree_get_the_pooled_wilson_interval_or_none_never_a_point():
    """Two seeds with no collision printed 0.0 [0.0, 0.0]; two with the same SPL, a point."""
    from navbench.evaluation.stats import wilson_interval
    from navbench.reporting.failures import mean_cell
    from navbench.reporting.tables import SeedResult

    seeds = [
        SeedResult(f"s{k}", str(k), {"collision_rate": 0.0, "spl": 0.8, "episodes": 50.0})
        for k in range(2)
    ]
    collisions = mean_cell(seeds, "collision_rate", 100.0, 0)
    assert collisions.mean == 0.0 and collisions.low == 0.0
    assert collisions.high == pytest.approx(100 * wilson_interval(0, 100)[1])
    assert collisions.high > 3.0
    spl = mean_cell(seeds, "spl", 1.0, 0)
    assert spl.mean == pytest.approx(0.8) and spl.low != spl.low and spl.high != spl.high
