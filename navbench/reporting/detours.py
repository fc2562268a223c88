"""Success by how far the way to the goal bends: on a static map, the held-out scenarios of
each map split by their shortest path over the straight start-goal line (the oracle's plan at
the robot's inflation), clean.

A ratio near 1 is a goal in plain sight down an open floor or corridor; a larger one is a goal
behind walls, reached through doors or round the end of a shelf row, where driving at the goal
leads into the wall between. Where an agent's success falls with the ratio, its failures are
the building's turns, not its clutter; the classes hold the same scenarios for every row (the
same seeds), so the columns compare agents on the same ground.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from navbench.evaluation.conditions import Condition, place_order
from navbench.reporting.outcomes import SUCCESS, RowOutcomes
from navbench.reporting.rows import SeedResult
from navbench.reporting.tables import Cell, Table, results_rng, success_cell

#: The classes of shortest path / straight line: (lowest ratio, label), each up to the next.
DETOUR_CLASSES = ((1.0, "path/line < 1.1"), (1.1, "1.1-1.5"), (1.5, ">= 1.5"))


def detour_class(ratios: np.ndarray) -> np.ndarray:
    """The class index (0, 1, 2: :data:`DETOUR_CLASSES`) of each shortest path / straight line
    ratio (-1 for an unsolvable or unplanned scenario: ``inf`` or NaN)."""
    bounds = np.array([low for low, _ in DETOUR_CLASSES[1:]])
    out = np.searchsorted(bounds, ratios, side="right")
    return np.where(np.isfinite(ratios), out, -1)


def detour_table(outcomes: Sequence[RowOutcomes], seed: int = 0) -> Table:
    """Success (%) per map and detour class in the clean condition of each map, for each row:
    mean over seeds with the 95 % interval of :func:`~navbench.reporting.tables.success_cell`
    (each seed's success over the class's scenarios); rows or maps without the scenarios'
    shortest paths are left out."""
    clean = {c for row in outcomes for c in row.detours if c.clean and c.map}
    maps = sorted({c.place for c in clean}, key=place_order)
    columns = [f"{m}, {label}" for m in maps for _, label in DETOUR_CLASSES]
    title = "Success (%) by detour: the shortest path over the straight start-goal line, clean"
    table = Table("success_by_detour", title, "%", columns, {}, with_paper=False)
    for row in outcomes:
        cells: dict[str, Cell | None] = {}
        for cond in sorted(c for c in row.detours if c in clean):
            classes = detour_class(row.detours[cond])
            for index, (_, label) in enumerate(DETOUR_CLASSES):
                cells[f"{cond.place}, {label}"] = _class_cell(row, cond, classes == index, seed)
        if cells:
            table.cells[row.label] = cells
    return table


def _class_cell(row: RowOutcomes, cond: Condition, chosen: np.ndarray, seed: int) -> Cell | None:
    episodes = int(chosen.sum())
    if episodes == 0:
        return None
    results = []
    for name, codes in row.conditions[cond].items():
        if len(codes) != len(chosen):  # a seed that played other scenarios
            continue
        wins = np.frombuffer(codes.encode(), dtype=np.uint8) == ord(SUCCESS)
        stats = {"success_rate": float(wins[chosen].mean()), "episodes": float(episodes)}
        results.append(SeedResult(f"{row.label}:{name}", name, stats))
    if not results:
        return None
    return success_cell(results, results_rng(results, seed))
