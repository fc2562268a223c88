"""The report's figures: training curves over seeds (the paper's Figures 7-8) and one
trajectory with its speed profile per obstacle count (Figure 9), driven by the best trained
row (:func:`trajectory_row`) or the one ``navbench report --trajectory-row`` names."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from navbench.evaluation.conditions import place_name
from navbench.reporting.tables import ReportRow
from navbench.tracking import Tracker


def _history(tracker: Tracker, run_id: str, key: str) -> tuple[np.ndarray, np.ndarray]:
    points = sorted((m.step, m.value) for m in tracker.metric_history(run_id, key))
    if not points:
        return np.zeros(0), np.zeros(0)
    steps, values = zip(*points, strict=True)
    return np.asarray(steps, dtype=float), np.asarray(values, dtype=float)


#: Option of ``navbench report`` that names the row whose trajectories are drawn.
ROW_OPTION = "--trajectory-row"


def write_figures(
    tracker: Tracker, rows: Sequence[ReportRow], out: Path, trajectory: str | None = None
) -> list[Path]:
    """Training reward and success curves (mean and band over seeds, the paper's Figures 7-8)
    and one trajectory with its speed profile at 100, 150 and 200 obstacles (Figure 9), drawn
    with the first seed of :func:`trajectory_row` (the row labelled ``trajectory``, else the
    best trained row) on the first held-out scenario (at the obstacle counts evaluated, where
    the room is too small for 100-200). Returns the PNGs written."""

    from navbench.reporting.plots import save_figure, training_curves_figure

    trained = drawable_rows(rows)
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
    drawn = trajectory_row(rows, trajectory)
    why = "best success" if len(trained) > 1 else "the only trained row"
    why = f"named with {ROW_OPTION}" if trajectory is not None else why
    return files + (trajectory_figures(tracker, drawn, out, why) if drawn else [])


def drawable_rows(rows: Sequence[ReportRow]) -> list[ReportRow]:
    """The rows whose trajectory can be drawn: training rows with evaluated seeds (a policy
    to drive), in the report's order."""
    return [r for r in rows if r.kind == "train" and _seed_runs(r)]


def clean_rates(row: ReportRow, counts: set[int | str] | None = None) -> tuple[float, float]:
    """``(success rate, collision rate)`` (0-1) of ``row`` without faults or noise: the mean
    over seeds at each clean obstacle count (of ``counts``; None: every one it was evaluated
    at), then over the counts; NaN for a rate it has none of."""
    clean = {c.place: res for c, res in row.by_condition().items() if c.clean}
    per_count = [res for n, res in clean.items() if counts is None or n in counts]

    def mean_of(key: str) -> float:
        values = [[r.stats[key] for r in res if key in r.stats] for res in per_count]
        means = [float(np.mean(v)) for v in values if v]  # a count without it: none
        return float(np.mean(means)) if means else float("nan")

    return mean_of("success_rate"), mean_of("collision_rate")


def trajectory_row(rows: Sequence[ReportRow], name: str | None = None) -> ReportRow | None:
    """The row whose trajectories the report draws: the trained row labelled ``name`` (as the
    tables print it), else the trained row with the highest success rate without faults or
    noise (:func:`clean_rates`, at the obstacle counts every trained row was evaluated at, or
    each row's own where they share none), ties to the lower collision rate, then the label.
    None when no row was trained; ``ValueError`` naming :data:`ROW_OPTION` and listing the
    choices when ``name`` is not a trained row."""
    candidates = drawable_rows(rows)
    if name is not None:
        found = next((r for r in candidates if r.label == name), None)
        if found is None:
            choices = ", ".join(repr(r.label) for r in candidates) or "none (no trained row)"
            raise ValueError(
                f"{ROW_OPTION}: {name!r} is not a trained row of the report (a trajectory "
                f"needs a policy to drive); choose one of: {choices}"
            )
        return found
    if not candidates:
        return None
    shared = shared_clean_counts(candidates)

    def rank(row: ReportRow) -> tuple[float, float, str]:
        success, collisions = clean_rates(row, shared)
        worst = float("inf")  # a rate the row has none of (NaN) ranks it last
        return (
            -success if success == success else worst,
            collisions if collisions == collisions else worst,
            row.label,
        )

    return min(candidates, key=rank)


def shared_clean_counts(rows: Sequence[ReportRow]) -> set[int | str] | None:
    """The obstacle counts every one of ``rows`` was evaluated at without faults or noise
    (None when they share none: each row is then ranked on its own)."""
    counts = [{c.place for c in r.by_condition() if c.clean} for r in rows]
    shared = set.intersection(*counts) if counts else set()
    return shared or None


def trajectory_note(rows: Sequence[ReportRow], name: str | None = None) -> str:
    """One Markdown line saying which row ``trajectory_<n>.png`` show and why ("" when no row
    was trained)."""
    row = trajectory_row(rows, name)
    if row is None:
        return ""
    seed = _seed_runs(row)[0][0]
    if name is not None:
        return f"Trajectories: row {row.label} (seed {seed}), named with `{ROW_OPTION}`.\n"
    candidates = drawable_rows(rows)
    if len(candidates) == 1:
        return f"Trajectories: row {row.label} (seed {seed}), the only trained row.\n"
    success, collisions = clean_rates(row, shared_clean_counts(candidates))
    rates = f"{100 * success:.1f} % success" if success == success else "no clean success rate"
    if collisions == collisions:
        rates += f", {100 * collisions:.1f} % collisions"
    return (
        f"Trajectories: row {row.label} (seed {seed}), the trained row with the highest success "
        f"rate without faults or noise ({rates}; ties: fewer collisions, then the label; "
        f"another with `{ROW_OPTION} NAME`).\n"
    )


def trajectory_figures(tracker: Tracker, row: ReportRow, out: Path, why: str = "") -> list[Path]:
    """One trajectory with its speed profile per obstacle count (100, 150, 200, or the three
    largest evaluated in a smaller room), driven by the row's first seed on the first held-out
    scenario, the title naming the row (and ``why`` it was drawn); returns the PNGs written."""
    import tempfile

    from navbench.envs.features import world_env_config, world_features
    from navbench.envs.seeds import EVALUATION_SEED_BASE
    from navbench.evaluation.episodes import trace_episode
    from navbench.evaluation.run_targets import run_algo_and_env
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
    label = f"{row.label} ({why})" if why else row.label
    for place, params in _drawn_places(row, env.name, env.params()):
        trace = trace_episode(policy, EVALUATION_SEED_BASE, params, env.name)
        where = place_name(place)
        title = f"row {label}, seed {seed}, {where}, held-out scenario {EVALUATION_SEED_BASE}"
        config = world_env_config(env.name, params)
        files.append(save_episode_png(out / f"trajectory_{place}.png", config, trace, title=title))
    return files


def _drawn_places(
    row: ReportRow, env_name: str, params: dict[str, Any]
) -> list[tuple[int | str, dict[str, Any]]]:
    """Where the report draws ``row``'s episodes, with the env parameters of each: every map it
    was evaluated on whose file the run's world names (or a packaged one), else the paper's
    obstacle counts that fit the room (a smaller room: its three largest evaluated counts)."""
    from navbench.envs.features import world_env_config
    from navbench.envs.mapworld.config import PACKAGED_MAPS
    from navbench.evaluation.conditions import map_entry

    maps = row.maps()
    if maps:
        drawn = []
        for label in maps:
            try:
                entry = map_entry(params.get("map"), label)
            except ValueError:  # a map it was only evaluated on: drawn if navbench ships it
                entry = label if label in PACKAGED_MAPS else None
            if entry is not None:
                drawn.append((label, {**params, "map": entry}))
        return drawn  # type: ignore[return-value]
    sites = world_env_config(env_name, {**params, "n_obstacles": 0}).n_sites
    counts = [n for n in (100, 150, 200) if n <= sites]
    counts = counts or sorted({c.obstacles for c in row.by_condition()})[-3:]  # a smaller room
    return [(n, {**params, "n_obstacles": n}) for n in counts]


def _seed_runs(row: ReportRow) -> list[tuple[str, str]]:
    """(seed, run id) of a training row's seeds, sorted by seed."""
    seeds = {(s.seed, s.run_id) for res in row.conditions.values() for s in res if s.seed != "-"}
    return sorted(seeds, key=lambda p: int(p[0]))
