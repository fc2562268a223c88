"""``navbench demo``: one IndoorNav episode driven by the reactive controller, drawn to PNG."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np


@dataclass(frozen=True)
class DemoResult:
    """Outcome of a demo episode: ``outcome`` is success, collision or timeout; ``steps`` the
    episode length, ``time_s`` its duration (s), ``path_length_m`` the distance driven (m)."""

    outcome: str
    steps: int
    time_s: float
    path_length_m: float
    picture: Path


def run_demo(obstacles: int = 150, seed: int = 0, out: str | Path = "runs/demo.png") -> DemoResult:
    """Run one episode of ``navbench/IndoorNav-v0`` with ``obstacles`` cylinders (scenario seed
    ``seed``) under :class:`~navbench.agents.baselines.reactive.ReactiveController` and save
    its picture."""
    from navbench.agents.baselines.reactive import ReactiveController
    from navbench.envs import IndoorNavConfig
    from navbench.evaluation.episodes import trace_episode
    from navbench.reporting.plots import save_episode_png

    config = IndoorNavConfig(n_obstacles=obstacles)
    trace = trace_episode(ReactiveController(config), seed, {"n_obstacles": obstacles})
    title = f"IndoorNav-v0, {obstacles} obstacles, scenario seed {seed}, reactive controller"
    picture = save_episode_png(out, config, trace, title=title)
    length = float(np.linalg.norm(np.diff(trace.path, axis=0), axis=1).sum())
    steps = len(trace.path) - 1
    return DemoResult(trace.outcome, steps, steps * config.dt, length, picture)
