"""``navbench bench train``: agent-steps per second of populations, beside their floor and SB3.

Paper hyperparameters (2 x 128 networks, batch 32, a 100 000-transition buffer) except that
learning starts after 256 transitions, so that every timed step includes an update; one robot
per agent; torch threads as a run without ``train.threads`` has them: each population first
times its own steps at each count (:class:`~navbench.training.threads.ThreadChoice`) and is
then timed at the count chosen.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

from navbench.bench.floor import step_floor
from navbench.bench.sb3 import SB3_MISSING, bench_sb3_td3, sb3_installed
from navbench.bench.timing import median_rate

#: Transitions stored before learning starts in the benchmark (then every step updates).
WARMUP = 256
#: Steps whose matrix products make up one floor measurement (a whole TD3 policy-delay cycle).
FLOOR_STEPS = 2
#: The algorithms timed by default; "td3" keeps its historical key "navbench" in the result.
ALGOS = ("td3", "sac")


def _trainer(algo: str, agents: int, obstacles: int, seed: int) -> Any:
    """A population of ``agents`` agents of ``algo``, past its warm-up (every step learns)."""
    from navbench.agents import ALGOS as REGISTRY
    from navbench.training.threads import configure_torch_threads
    from navbench.training.trainer import PopulationTrainer

    configure_torch_threads(agents)
    config = REGISTRY.get(algo).make_config(learning_starts=WARMUP)
    seeds = [seed + i for i in range(agents)]
    trainer = PopulationTrainer([config] * agents, seeds, {"n_obstacles": obstacles}, algo=algo)
    for _ in range(WARMUP + 10):
        trainer.step()
    return trainer


def profile_steps(trainer: Any, steps: int) -> dict[str, float]:
    """Milliseconds per step spent in each phase of ``steps`` steps of ``trainer`` (see
    :mod:`navbench.profiling`), plus ``"other"`` (the rest) and ``"total"``."""
    from navbench.profiling import recording

    with recording() as totals:
        start = time.perf_counter()
        for _ in range(steps):
            trainer.step()
        wall = time.perf_counter() - start
    per_step = {name: 1e3 * seconds / steps for name, seconds in totals.items()}
    per_step["other"] = 1e3 * wall / steps - sum(per_step.values())
    per_step["total"] = 1e3 * wall / steps
    return per_step


def bench_population(
    algo: str, agents: int, obstacles: int, steps: int, repeats: int, seed: int, profile: bool
) -> dict[str, Any]:
    """One population's figures: ``sps`` (agent-steps/s, median of ``repeats``), ``floor``
    (agent-steps/s if a step cost only its matrix products), ``matmul_gflops``, ``threads``
    (the count its own timing chose), ``thread_trial`` (ms per step at each count tried) and,
    with ``profile``, ``profile`` (ms per step by phase)."""
    from navbench.training.threads import ThreadChoice

    trainer = _trainer(algo, agents, obstacles, seed)
    choice = ThreadChoice()  # as a run's: its own steps, timed at each thread count
    while not choice.settled:
        choice.timed(trainer.step)

    def run() -> int:
        for _ in range(steps):
            trainer.step()
        return steps * agents

    out: dict[str, Any] = {
        "sps": median_rate(run, repeats),
        "threads": choice.chosen,
        "thread_trial": {str(c): 1e3 * s for c, s in (choice.trials or [{}])[-1].items()},
    }

    def cycle() -> None:
        for _ in range(FLOOR_STEPS):
            trainer.step()

    floor = step_floor(cycle, agents * FLOOR_STEPS)
    out["floor"], out["matmul_gflops"] = floor["agent_steps_per_s"], floor["matmul_gflops"]
    if profile:
        out["profile"] = profile_steps(trainer, steps)
    return out


def bench_train(
    sizes: Sequence[int] = (1, 4, 8, 16),
    obstacles: int = 150,
    steps: int = 300,
    repeats: int = 3,
    include_sb3: bool = True,
    seed: int = 0,
    algos: Sequence[str] = ALGOS,
    profile: bool = False,
) -> dict[str, object]:
    """Agent-steps per second of training with one gradient update per env step.

    Returns ``{"navbench": {str(K): sps}}`` (TD3), ``"sac": {...}`` for each other algorithm
    timed, ``"floor"``, ``"matmul_gflops"``, ``"threads"`` and ``"thread_trial"`` (ms per step
    at each thread count tried) (``{algo: {str(K): value}}``),
    ``"profile"`` with ``profile`` (``{algo: {str(K): {phase: ms per step}}}``), and
    ``"sb3_td3"`` (SB3's TD3 env-steps/s on the same env, networks, batch, buffer, noise and
    update schedule, one thread: its fastest setting here) or ``"sb3_skipped": why``, and
    ``"machine"``: what they ran on (:func:`~navbench.bench.machine.machine_info`).
    """
    import torch

    from navbench.bench.machine import machine_info

    machine = machine_info()  # before SB3's row sets torch to one thread

    result: dict[str, Any] = {}
    extras: dict[str, dict[str, dict[str, Any]]] = {
        "floor": {},
        "matmul_gflops": {},
        "threads": {},
        "thread_trial": {},
    }
    if profile:
        extras["profile"] = {}
    for algo in algos:
        rows: dict[str, float] = {}
        for k in sizes:
            figures = bench_population(algo, k, obstacles, steps, repeats, seed, profile)
            rows[str(k)] = figures["sps"]
            for key, table in extras.items():
                table.setdefault(algo, {})[str(k)] = figures[key]
        result["navbench" if algo == "td3" else algo] = rows
    result.update(extras)
    if include_sb3 and not sb3_installed():
        result["sb3_skipped"] = SB3_MISSING
    elif include_sb3:
        torch.set_num_threads(1)
        result["sb3_td3"] = bench_sb3_td3(obstacles, steps, repeats, WARMUP, seed)
    return {**result, "machine": machine}
