"""The report's figures: training curves over seeds (the paper's Figures 7-8) and one
trajectory with its speed profile per obstacle count (Figure 9)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from navbench.reporting.tables import ReportRow
from navbench.tracking import Tracker


def _history(tracker: Tracker, run_id: str, key: str) -> tuple[np.ndarray, np.ndarray]:
    points = sorted((m.step, m.value) for m in tracker.metric_history(run_id, key))
    if not points:
        return np.zeros(0), np.zeros(0)
    steps, values = zip(*points, strict=True)
    return np.asarray(steps, dtype=float), np.asarray(values, dtype=float)


def write_figures(tracker: Tracker, rows: Sequence[ReportRow], out: Path) -> list[Path]:
    """Training reward and success curves (mean and band over seeds, the paper's Figures 7-8)
    and one trajectory with its speed profile at 100, 150 and 200 obstacles (Figure 9), drawn
    with the first training run's first seed on the first held-out scenario (at the obstacle
    counts evaluated, where the room is too small for 100-200)."""

    from navbench.reporting.plots import save_figure, training_curves_figure

    trained = [r for r in rows if r.kind == "train" and _seed_runs(r)]
    files: list[Path] = []
    if not trained:
        return files
    returns: dict[str, list[tuple[np.ndarray, np.ndarray]]] = {}
    success: dict[str, list[tuple[np.ndarray, np.ndarray]]] = {}
    for row in trained:
        for _, run_id in _seed_runs(row):
            returns.setdefault(row.label, []).append(_history(tracker, run_id, "episode_return"))
            success.setdefault(row.label, []).append(_history(tracker, run_id, "success"))
    files.append(
        save_figure(
            training_curves_figure(
                returns, "episode reward (rolling mean of 100)", "Training reward"
            ),
            out / "training_reward.png",
        )
    )
    files.append(
        save_figure(
            training_curves_figure(
                success,
                "success rate (%, rolling mean of 100)",
                "Training success rate",
                scale=100.0,
            ),
            out / "training_success.png",
        )
    )
    return files + trajectory_figures(tracker, trained[0], out)


def trajectory_figures(tracker: Tracker, row: ReportRow, out: Path) -> list[Path]:
    """One trajectory with its speed profile per obstacle count (100, 150, 200, or the three
    largest evaluated in a smaller room), driven by the row's first seed on the first held-out
    scenario; returns the PNGs written."""
    import tempfile

    from navbench.envs.features import world_env_config, world_features
    from navbench.envs.seeds import EVALUATION_SEED_BASE
    from navbench.evaluation.episodes import trace_episode
    from navbench.evaluation.targets import run_algo_and_env
    from navbench.reporting.plots import save_episode_png
    from navbench.training.checkpoints import load_policy
    from navbench.training.tracked_loop import policy_file_name

    files = []
    seed, run_id = _seed_runs(row)[0]
    with tempfile.TemporaryDirectory() as tmp:
        algo, env, _ = run_algo_and_env(tracker, row.run_id, Path(tmp))
        name = f"policy/{policy_file_name(algo, int(seed))}"
        policy = load_policy(tracker.download(run_id, name, Path(tmp) / "policy"))
    if not world_features(env.name).scene:  # the world does not say navbench can draw it
        return files
    sites = world_env_config(env.name, {**env.params(), "n_obstacles": 0}).n_sites
    counts = [n for n in (100, 150, 200) if n <= sites]
    counts = counts or sorted({c.obstacles for c in row.by_condition()})[-3:]  # a smaller room
    for n in counts:
        params = {**env.params(), "n_obstacles": n}
        trace = trace_episode(policy, EVALUATION_SEED_BASE, params, env.name)
        title = f"{row.label} seed {seed}, {n} obstacles, held-out scenario {EVALUATION_SEED_BASE}"
        config = world_env_config(env.name, params)
        files.append(save_episode_png(out / f"trajectory_{n}.png", config, trace, title=title))
    return files


def _seed_runs(row: ReportRow) -> list[tuple[str, str]]:
    """(seed, run id) of a training row's seeds, sorted by seed."""
    seeds = {(s.seed, s.run_id) for res in row.conditions.values() for s in res if s.seed != "-"}
    return sorted(seeds, key=lambda p: int(p[0]))
