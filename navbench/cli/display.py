"""What the terminal shows: the training progress display and the evaluation table (rich).

On a terminal the trainer shows one live bar per seed (episodes done / total, recent success
rate and return, smoothed steps/s, time left); elsewhere (logs, CI) it prints a plain line per
seed each time another tenth of the run is done, with the same numbers, the time elapsed and
the time left; ``quiet`` shows nothing but the final summary.
"""

from __future__ import annotations

import contextlib
import signal
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from types import TracebackType
from typing import Any

from rich.console import Console
from rich.markup import escape
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TextColumn,
    TimeRemainingColumn,
)
from rich.table import Table

#: Weight of the newest steps/s reading in the smoothed one (an exponential moving average).
SMOOTHING = 0.2


def duration(seconds: float) -> str:
    """``seconds`` as people read a duration: ``42 s``, ``3 min 05 s``, ``1 h 02 min``."""
    whole = round(seconds)
    if whole < 60:
        return f"{whole} s"
    if whole < 3600:
        return f"{whole // 60} min {whole % 60:02d} s"
    return f"{whole // 3600} h {whole % 3600 // 60:02d} min"


class TrainDisplay:
    """A :class:`~navbench.training.run.TrainObserver` that draws with rich."""

    def __init__(self, console: Console, quiet: bool = False) -> None:
        self.console = console
        self.quiet = quiet
        self.live = console.is_terminal and not quiet
        self.progress: Progress | None = None
        self.tasks: dict[int, Any] = {}
        self.total = 0
        self.run_name = ""  # the training run's name in MLflow (known when it starts)
        self.seeds: list[int] = []
        self.next_line: dict[int, int] = {}
        self.started_at = time.monotonic()
        self.done_at_start: dict[int, int] = {}  # episodes each agent had when this began
        self.sps: dict[int, float] = {}  # smoothed robot-steps/s per agent
        #: per agent: when (monotonic s) and at which episode it was first seen learning
        self.learning_since: dict[int, tuple[float, int]] = {}

    # context manager: the live display exists only while training runs
    def __enter__(self) -> TrainDisplay:
        if self.live:
            self.progress = Progress(
                TextColumn("[bold]seed {task.fields[seed]}"),
                BarColumn(),
                MofNCompleteColumn(),
                TextColumn("success {task.fields[success]:>4.0%}"),
                TextColumn("return {task.fields[ret]:>7.1f}"),
                TextColumn("{task.fields[sps]:>6.0f} steps/s"),
                TimeRemainingColumn(),
                console=self.console,
                transient=False,
            )
            self.progress.start()
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        trace: TracebackType | None,
    ) -> None:
        if self.progress is not None:
            self.progress.stop()
            self.progress = None

    # observer
    def started(self, spec: Any, parent_id: str, episodes_done: list[int]) -> None:
        from navbench.training.run import training_run_name

        self.total = spec.train.episodes
        self.seeds = list(spec.train.seeds)
        self.run_name = training_run_name(spec)
        resumed = any(episodes_done)
        if not self.quiet:
            verb = "resuming" if resumed else "training"
            variant = spec.algo.variant()
            what = spec.algo.name if variant == spec.algo.name else f"{variant} ({spec.algo.name})"
            self.console.print(
                f"{verb} {what} on {spec.env.name}: {len(self.seeds)} seed(s) x "
                f"{self.total} episodes; MLflow run [bold]{parent_id}[/] named "
                f"{escape(self.run_name)} (experiment {escape(spec.tracking.experiment)})",
                highlight=False,
                soft_wrap=True,
            )
        self.started_at = time.monotonic()
        for agent, seed in enumerate(self.seeds):
            done = min(episodes_done[agent], self.total)
            self.done_at_start[agent] = done
            self.next_line[agent] = (done * 10 // self.total + 1) * self.total // 10
            if self.progress is not None:
                self.tasks[agent] = self.progress.add_task(
                    "", total=self.total, completed=done, seed=seed, success=0.0, ret=0.0, sps=0.0
                )

    def progressed(self, agent: int, episodes: int, success: float, ret: float, sps: float) -> None:
        previous = self.sps.get(agent)
        sps = sps if previous is None else SMOOTHING * sps + (1 - SMOOTHING) * previous
        self.sps[agent] = sps
        if self.progress is not None:
            self.progress.update(
                self.tasks[agent], completed=episodes, success=success, ret=ret, sps=sps
            )
        elif not self.quiet and episodes >= self.next_line.get(agent, 0):
            now = time.monotonic()
            self.console.print(
                f"seed {self.seeds[agent]}: {episodes}/{self.total} episodes, recent success "
                f"{success:.0%}, return {ret:.1f}, {sps:.0f} steps/s, "
                f"{duration(now - self.started_at)} elapsed, "
                f"{self._time_left(agent, episodes, now)} left",
                highlight=False,
                soft_wrap=True,
            )
            self.next_line[agent] = episodes + max(1, self.total // 10)

    def _time_left(self, agent: int, episodes: int, now: float) -> str:
        """The time agent ``agent`` needs for the rest of its episodes at its pace since it
        was first seen learning in this session ("?" before: the random exploration before
        learning starts runs many times faster than learning)."""
        since = self.learning_since.get(agent)
        done_here = 0 if since is None else episodes - since[1]
        if since is None or done_here <= 0:
            return "?"
        return duration((now - since[0]) * max(self.total - episodes, 0) / done_here)

    def learning_started(self, agent: int, episode: int) -> None:
        """Agent ``agent`` is learning as of ``episode`` (at the session's start where it
        resumes learning): its time left is timed from here."""
        resumed = episode == self.done_at_start.get(agent)
        self.learning_since[agent] = (self.started_at if resumed else time.monotonic(), episode)

    def validated(self, agent: int, episode: int, success_rate: float) -> None:
        if not self.quiet:
            self.console.print(
                f"seed {self.seeds[agent]}: validation success {success_rate:.0%} "
                f"after {episode} episodes",
                highlight=False,
                soft_wrap=True,
            )

    def checkpointed(self, path: Path) -> None:
        pass

    def summary(self, outcome: Any) -> None:
        """The closing lines: run id, where things are, what to run next."""
        from navbench.training.tracked_loop import store_flags

        run = outcome.parent_run_id
        flags = store_flags(outcome.checkpoint, outcome.tracking_uri)
        if outcome.finished:
            self.console.print(
                f"[green]finished[/] MLflow run [bold]{run}[/]", highlight=False, soft_wrap=True
            )
        else:
            self.console.print(
                f"[yellow]stopped[/] (episodes per seed: {', '.join(map(str, outcome.episodes))}); "
                "checkpoint saved. "
                f"Continue with: navbench train --resume {run}{flags}",
                highlight=False,
                soft_wrap=True,
            )
        self.console.print(f"artifacts: {outcome.artifact_uri}", highlight=False, soft_wrap=True)
        self.console.print(f"checkpoint: {outcome.checkpoint}", highlight=False, soft_wrap=True)
        for path in outcome.policies.values():
            self.console.print(f"policy: {path}", highlight=False, soft_wrap=True)
        if outcome.finished:
            self.console.print(
                f"next: navbench evaluate {run}{flags}   (or latest:{escape(self.run_name)};"
                " the run's eval: section: episodes, obstacle counts, faults, noise; flags"
                " override)",
                highlight=False,
                soft_wrap=True,
            )


@contextlib.contextmanager
def stop_on_interrupt(display: TrainDisplay) -> Iterator[Callable[[], bool]]:
    """A ``should_stop`` flag raised by the first Ctrl-C (or SIGTERM): training stops at the
    next step and saves a checkpoint. A second Ctrl-C interrupts at once."""
    requested = {"stop": False}
    previous = {}

    def handler(signum: int, frame: Any) -> None:
        if requested["stop"]:
            raise KeyboardInterrupt
        requested["stop"] = True
        if signum == signal.SIGTERM:  # from a scheduler or `kill`: nobody presses Ctrl-C
            display.console.print("[yellow]terminated: stopping after this step...[/]")
        else:
            display.console.print("[yellow]stopping after this step (Ctrl-C again to abort)...[/]")

    for sig in (signal.SIGINT, signal.SIGTERM):
        with contextlib.suppress(ValueError):  # not the main thread: no handler
            previous[sig] = signal.signal(sig, handler)
    try:
        yield lambda: requested["stop"]
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)


def evaluation_table(rows: list[dict[str, Any]], kind: str = "outcome") -> Table:
    """Summary rows as a rich table that fits 100 columns: who, the condition (obstacles, then
    a fault and sensor noise where there is one), and every registered metric of ``kind``
    (:attr:`~navbench.evaluation.metric.Metric.table`: ``outcome``; ``motion`` for the path,
    smoothness, clearance and decision-time metrics; ``pedestrians``; a metric no row defines,
    such as the pedestrian ones in a world without pedestrians, is left out). Rates in %, the
    success rate's 95 % interval in brackets, conditions as people write them
    (``12 obst., runaway 0.1, noise 0.05``). The CSV (``--out``) has every column."""
    from navbench.evaluation import metrics
    from navbench.evaluation.conditions import Condition

    shown = [m for m in metrics.METRICS if m.title and m.table == kind]
    if kind != "outcome":
        shown = [m for m in shown if any(r.get(m.name) == r.get(m.name) for r in rows)]
    title = {
        "outcome": "evaluation on held-out scenarios (95 % intervals)",
        "motion": "how they drove (means over episodes, m and s; the CSV has the intervals)",
        "pedestrians": "pedestrians (means over episodes)",
    }[kind]
    table = Table(title=title, box=None, pad_edge=False, header_style="bold")
    for name in ("algo", "seed", "condition", *(m.title for m in shown)):
        justify = "left" if name in ("algo", "condition") else "right"
        # a long condition wraps onto a second line in a narrow terminal; nothing is cut
        table.add_column(name, justify=justify, no_wrap=name != "condition")
    for r in rows:
        where = Condition.of_row(r)
        condition = where.label
        who = [r["algo"], "-" if r["seed"] is None else str(r["seed"]), condition]
        table.add_row(*who, *(m.cell(r) for m in shown))
    return table


def phase_table(totals: dict[str, float], seconds: float) -> Table:
    """Seconds and share of ``seconds`` (the wall time) per phase (see
    :mod:`navbench.profiling`), largest first, with the rest as "other"."""
    table = Table("phase", "seconds", "share", title=f"where {seconds:,.1f} s went")
    for name, spent in sorted(totals.items(), key=lambda item: -item[1]):
        table.add_row(name, f"{spent:,.2f}", f"{spent / max(seconds, 1e-9):.0%}")
    rest = seconds - sum(totals.values())
    table.add_row("other", f"{rest:,.2f}", f"{rest / max(seconds, 1e-9):.0%}")
    return table
