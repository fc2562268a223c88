"""Evaluations replaced by smaller ones: a report cell holds a condition's newest evaluation,
so a quick ``--episodes 4`` check after a 20-episode evaluation is what the tables show. The
report says where that happened: a training run's seed carries the largest earlier count in a
tag (:data:`~navbench.evaluation.recording.EARLIER_EPISODES_TAG`, written as ``navbench
evaluate`` replaces it), a baseline's older runs hold theirs.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from navbench.evaluation.conditions import Condition
from navbench.evaluation.recording import EARLIER_EPISODES_TAG

if TYPE_CHECKING:
    from navbench.reporting.rows import SeedResult

#: The key of a baseline's (or outside agent's) one result per condition.
OWN = "-"


class Replaced:
    """The largest episode count of the evaluations replaced in one row, per condition (as
    the report merges them: :meth:`Condition.normalised`) and per result (a seed run's id,
    or :data:`OWN` for a row whose newest run's result replaces the older runs')."""

    def __init__(self) -> None:
        self.earlier: dict[Condition, dict[str, float]] = {}

    def seed_run(self, run: Any) -> None:
        """Take the counts a seed run's tags hold (keys as evaluated or normalised)."""
        for key, value in run.data.tags.items():
            if not key.startswith(EARLIER_EPISODES_TAG):
                continue
            cond = Condition.from_key(key.removeprefix(EARLIER_EPISODES_TAG))
            if cond is not None:
                self._keep(cond.normalised(), run.info.run_id, float(value))

    def own_result(self, cond: Condition, before: list[SeedResult]) -> None:
        """Take the count of a baseline's older result ``before`` (if any) of ``cond``, which
        a newer run's result is about to replace."""
        for result in before:
            self._keep(cond, OWN, result.stats.get("episodes", 0.0))

    def _keep(self, cond: Condition, who: str, episodes: float) -> None:
        counts = self.earlier.setdefault(cond, {})
        counts[who] = max(counts.get(who, 0.0), episodes)

    def notes(self, conditions: dict[Any, list[SeedResult]]) -> list[str]:
        """A line per condition whose results (``conditions``, the row's final ones) have
        fewer episodes than an evaluation they replaced, naming the seeds and counts."""
        lines = []
        for cond, counts in self.earlier.items():
            shrunk: dict[tuple[int, int], list[str]] = {}
            for result in conditions.get(cond, []):
                earlier = counts.get(result.run_id, counts.get(OWN, 0.0))
                now = result.stats.get("episodes", 0.0)
                if earlier > now:
                    shrunk.setdefault((int(earlier), int(now)), []).append(result.seed)
            for (earlier, now), seeds in sorted(shrunk.items()):
                lines.append(replaced_line(cond, seeds, earlier, now))
        return lines


def replaced_line(cond: Condition, seeds: list[str], earlier: int, now: int) -> str:
    """The note of a condition whose newest evaluation (of ``seeds``) has ``now`` episodes a
    seed where an earlier one had ``earlier``."""
    named = seed_order([s for s in seeds if s != OWN])
    who = f"{'seeds' if len(named) > 1 else 'seed'} {', '.join(named)} " if named else ""
    return (
        f"{cond.label}: {who}evaluated with {earlier} episodes, later with {now}; every table"
        f" uses the later (evaluate again with --episodes {earlier} to compare on equal numbers)"
    )


def seed_order(seeds: list[str]) -> list[str]:
    """Seed labels in numeric order where they are numbers (``2`` before ``10``)."""
    return sorted(set(seeds), key=lambda s: (0, int(s), "") if s.isdigit() else (1, 0, s))
