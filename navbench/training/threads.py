"""torch's thread count for training: a fixed rule, and a choice made by timing the loop.

Whether more cores speed a training step up depends on the sizes of the step's matrix products
and on the machine at that hour. ``navbench bench train --json`` at 12b518e on a 2-core AMD EPYC
(Zen 2) timed a lone TD3 agent (1 robot, batch 32) at 1.54 ms a step on one thread and 1.55 on
two, a population of 8 at 4.83 and 4.18 ms, of 16 at 9.22 and 7.31 ms; the same kind of machine
ran one agent with 8 robots and batch 128 faster on two threads at one hour and on one the next.
No fixed rule is right everywhere, so a run that names no ``train.threads`` lets a
:class:`ThreadChoice` time its own steps at each candidate count and keep the fastest.

A thread count changes no number, only time: ``tests/training/test_threads.py`` trains TD3,
SAC and DL-DDPG at one and two threads and compares them bit for bit. The fixed rule relied on
it already: agent k of a population (all cores) learns as the lone agent (one thread) does.
"""

from __future__ import annotations

import os
import statistics
import time
from collections.abc import Callable, Sequence
from typing import TypeVar

import torch

#: Populations at least this large start on all CPU cores for torch; a lone agent on one thread
#: (the fixed rule; a :class:`ThreadChoice` then times both).
MULTITHREAD_AGENTS = 2

#: How much faster (a fraction of the time per step) more threads must be to be kept.
MARGIN = 0.03

T = TypeVar("T")


def configure_torch_threads(agents: int, threads: int | None = None) -> int:
    """Set torch's intra-op threads for a population of ``agents`` (``threads`` overrides the
    rule of :data:`MULTITHREAD_AGENTS`); returns the number set."""
    from navbench.compiled import launch_threads

    launch_threads()  # before torch's setting: its start would overwrite it
    if threads is None:
        threads = usable_cores() if agents >= MULTITHREAD_AGENTS else 1
    torch.set_num_threads(max(1, int(threads)))
    return torch.get_num_threads()


def usable_cores() -> int:
    """The CPU cores this process may run on (its affinity, which a container or ``taskset``
    narrows; ``os.cpu_count()`` where the platform has none)."""
    if hasattr(os, "sched_getaffinity"):
        return max(1, len(os.sched_getaffinity(0)))
    return os.cpu_count() or 1


def candidate_counts(cores: int | None = None) -> tuple[int, ...]:
    """The thread counts a :class:`ThreadChoice` compares on a machine of ``cores`` cores
    (default: :func:`usable_cores`): one, half of them and all of them, each once."""
    cores = max(1, cores or usable_cores())
    return tuple(sorted({1, max(1, cores // 2), cores}))


class ThreadChoice:
    """Chooses torch's thread count by timing a loop's own steps.

    A trial runs ``rounds`` blocks of ``block`` steps at each of ``counts`` (the order turned
    around each round, so a machine that drifts favours no count) and keeps the count whose
    median seconds per step is lowest; a count with more threads must beat the fewest-thread
    leader by ``margin`` (a fraction), so that noise never spends cores for nothing. The
    choice is checked again after every ``recheck`` steps. Only steps that :meth:`timed` is told
    to count (those that learn) take part; the others run at the current setting.

    ``set_threads`` applies a count (default ``torch.set_num_threads``) and ``clock`` is the time
    source in seconds (default ``time.perf_counter``): a test passes its own.
    """

    def __init__(
        self,
        counts: Sequence[int] | None = None,
        block: int = 50,
        rounds: int = 3,
        recheck: int = 10_000,
        margin: float = MARGIN,
        set_threads: Callable[[int], None] = torch.set_num_threads,
        clock: Callable[[], float] = time.perf_counter,
    ) -> None:
        self.counts = tuple(sorted(set(candidate_counts() if counts is None else counts)))
        if not self.counts or self.counts[0] < 1 or min(block, rounds) < 1 or recheck < 0:
            raise ValueError(
                f"ThreadChoice: counts {counts}, block {block}, rounds {rounds}, recheck "
                f"{recheck}: need counts >= 1, block >= 1, rounds >= 1, recheck >= 0"
            )
        if not 0.0 <= margin < 1.0:
            raise ValueError(f"ThreadChoice: margin {margin}: need 0 <= margin < 1")
        self.block, self.rounds, self.recheck, self.margin = block, rounds, recheck, margin
        self._set, self._clock = set_threads, clock
        #: the count in use after the last trial (None before the first trial ends; a lone
        #: candidate is chosen at once)
        self.chosen: int | None = self.counts[0] if len(self.counts) == 1 else None
        #: every trial's medians, seconds per step by count, oldest first
        self.trials: list[dict[int, float]] = []
        self._plan: list[int] = []  # the counts of the trial's blocks still to run
        self._times: dict[int, list[float]] = {}
        self._block_seconds = 0.0
        self._block_steps = 0
        self._since_choice = 0
        if self.chosen is not None:
            set_threads(self.chosen)

    @property
    def settled(self) -> bool:
        """True once a trial has chosen and no new trial is running."""
        return self.chosen is not None and not self._plan

    def timed(self, step: Callable[[], T], counts: bool = True) -> T:
        """Run ``step()`` and return what it returns; if ``counts``, its wall time takes part
        in the trial (one is started when due, and the next count set when a block ends)."""
        if not counts or len(self.counts) == 1:
            return step()
        if not self._plan and (self.chosen is None or self._since_choice >= self.recheck):
            self._start_trial()
        start = self._clock()
        out = step()
        seconds = self._clock() - start
        if self._plan:
            self._record(seconds)
        else:
            self._since_choice += 1
        return out

    def again(self) -> None:
        """Run a new trial at the next counted step (the work changed: agents retired), unless
        one is running."""
        if self.chosen is not None and len(self.counts) > 1 and not self._plan:
            self._since_choice = self.recheck

    def _start_trial(self) -> None:
        """Plan the trial's blocks and set the first block's count."""
        order = list(self.counts)
        self._plan = []
        for r in range(self.rounds):
            self._plan += order if r % 2 == 0 else order[::-1]
        self._times = {c: [] for c in self.counts}
        self._block_seconds, self._block_steps = 0.0, 0
        self._set(self._plan[0])

    def _record(self, seconds: float) -> None:
        """Add one step to the running block; at a block's end, move to the next count or
        finish the trial."""
        self._block_seconds += seconds
        self._block_steps += 1
        if self._block_steps < self.block:
            return
        count = self._plan.pop(0)
        self._times[count].append(self._block_seconds / self._block_steps)
        self._block_seconds, self._block_steps = 0.0, 0
        if self._plan:
            self._set(self._plan[0])
            return
        medians = {c: statistics.median(t) for c, t in self._times.items()}
        self.trials.append(medians)
        self.chosen = fastest(medians, self.margin)
        self._since_choice = 0
        self._set(self.chosen)


def fastest(medians: dict[int, float], margin: float) -> int:
    """The thread count of ``medians`` (seconds per step by count) to keep: the fewest threads,
    unless a larger count is faster than the one kept so far by more than ``margin``."""
    kept = min(medians)
    for count in sorted(medians)[1:]:
        if medians[count] < medians[kept] * (1.0 - margin):
            kept = count
    return kept
