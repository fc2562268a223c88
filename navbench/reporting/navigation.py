"""The navigation field's metrics in the report: for each obstacle count evaluated without
faults or noise, one table of every registered metric that declares a report title
(:attr:`~navbench.evaluation.metric.Metric.report`: path length and efficiency, SoftSPL, BARN's
score, smoothness, clearance, pedestrians, decision time, and any metric a user registers).
A metric that no row has (the pedestrian ones in a static world, or runs evaluated before the
metric existed) is left out; so is a table with no metric at all."""

from __future__ import annotations

from collections.abc import Sequence

from navbench.evaluation.conditions import place_name, place_order
from navbench.reporting.failures import mean_cell
from navbench.reporting.tables import ReportRow, Table


def navigation_tables(rows: Sequence[ReportRow], seed: int = 0) -> list[Table]:
    """A table per clean obstacle count: the mean of each reported metric over seeds, scaled
    as the metric declares, with a 95 % bootstrap across seeds (one seed: the metric's own
    interval, see :func:`~navbench.reporting.failures.mean_cell`)."""
    from navbench.evaluation.metrics import METRICS

    reported = [m for m in METRICS if m.report]
    counts = sorted({c.place for r in rows for c in r.by_condition() if c.clean}, key=place_order)
    tables = []
    for n in counts:
        cells = {}
        for row in rows:
            # the last clean condition at n, as Tables 2 and 3 take it
            clean = {c.place: r for c, r in row.by_condition().items() if c.clean}.get(n)
            cells[row.label] = {
                m.report: mean_cell(clean, m.name, m.scale, seed) if clean else None
                for m in reported
            }
        kept = [m for m in reported if any(c[m.report] is not None for c in cells.values())]
        if not kept:
            continue
        title = f"Navigation metrics at {place_name(n)} without faults or noise (means)"
        table = Table(
            f"navigation_metrics_{str(n).replace(' ', '_')}",
            title,
            "see column",
            [],
            {},
            with_paper=False,
        )
        table.columns = [m.report for m in kept]
        table.cells = {label: {m.report: c[m.report] for m in kept} for label, c in cells.items()}
        table.digits = {m.report: m.digits for m in kept}
        tables.append(table)
    return tables
