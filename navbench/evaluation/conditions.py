"""Evaluation conditions and the evaluation of many agents on them.

A condition is one scenario family (obstacle count, fault mode and probability, sensor noise);
every agent plays the same held-out scenario seeds in every condition, so results pair up
across agents and conditions. Per condition the statistics are the success rate with a Wilson
95 % interval, collision and timeout rates, completion time, path length, clearance and SPL.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from navbench.evaluation.episodes import Controller, EpisodeResult, run_episodes
from navbench.evaluation.seeds import evaluation_seeds


@dataclass(frozen=True)
class Condition:
    """One evaluation scenario family: obstacle count, fault mode/probability, sensor noise."""

    obstacles: int
    fault: str
    fault_prob: float
    sensor_noise: float

    @property
    def key(self) -> str:
        """A metric-name-safe label, e.g. ``obstacles_150/delay_0.1/noise_0``."""
        fault = f"{self.fault}_{self.fault_prob:g}"
        return f"obstacles_{self.obstacles}/{fault}/noise_{self.sensor_noise:g}"

    def env_params(self, base: dict[str, Any]) -> dict[str, Any]:
        """``base`` env parameters with this condition applied."""
        fault = self.fault if self.fault_prob > 0 else "none"
        return {
            **base,
            "n_obstacles": self.obstacles,
            "action_fault": fault,
            "action_fault_prob": self.fault_prob if fault != "none" else 0.0,
            "sensor_noise_std": self.sensor_noise,
        }


def conditions(
    obstacles: Sequence[int],
    fault: str,
    fault_probs: Sequence[float],
    sensor_noise: Sequence[float],
) -> list[Condition]:
    """Every combination of the given obstacle counts, fault probabilities and noise levels."""
    return [
        Condition(int(n), fault, float(p), float(s))
        for n in obstacles
        for p in fault_probs
        for s in sensor_noise
    ]


def parse_conditions(
    obstacles: str, fault: str, fault_probs: str, sensor_noise: str
) -> list[Condition]:
    """The conditions of ``navbench evaluate``'s options (comma-separated lists, e.g.
    ``"100,150"``, ``"runaway"``, ``"0,0.1"``, ``"0"``); ``ValueError`` naming the option."""
    from navbench.spec import parse_float_list, parse_int_list

    if fault not in ("none", "delay", "runaway"):
        raise ValueError(f"--fault: must be none, delay or runaway, got {fault!r}")
    counts = parse_int_list(obstacles, "--obstacles")
    probs = parse_float_list(fault_probs, "--fault-prob")
    noises = parse_float_list(sensor_noise, "--sensor-noise")
    if any(not 0 <= p <= 1 for p in probs):
        raise ValueError(f"--fault-prob: probabilities must be in [0, 1], got {fault_probs}")
    if any(p > 0 for p in probs) and fault == "none":
        raise ValueError("--fault-prob: give --fault delay or --fault runaway with it")
    if any(s < 0 for s in noises):
        raise ValueError(f"--sensor-noise: must be >= 0, got {sensor_noise}")
    return conditions(counts, fault, probs, noises)


@dataclass(frozen=True)
class Agent:
    """Something to evaluate: a controller with its algorithm, seed and MLflow run (if any)."""

    algo: str
    seed: int | None
    controller: Controller
    run_id: str | None = None


def summarize(results: Sequence[EpisodeResult]) -> dict[str, float]:
    """Per-condition statistics: success rate with its Wilson 95 % interval, collision and
    timeout rates, mean completion time (s) of successful episodes with a 95 % interval, mean
    path length (m) of successful episodes, mean and smallest per-episode minimum clearance
    (m), and, where the oracle planned the scenarios, the solvable fraction and SPL (success
    weighted by the oracle's shortest path over the path driven, over solvable scenarios)."""
    from navbench.evaluation.stats import mean_interval, wilson_interval

    n = len(results)
    wins = [r for r in results if r.success]
    low, high = wilson_interval(len(wins), n)
    time_mean, time_low, time_high = mean_interval([r.time_s for r in wins])
    path_mean = float(np.mean([r.path_length_m for r in wins])) if wins else float("nan")
    clearances = [r.min_clearance_m for r in results]
    planned = [r for r in results if not math.isnan(r.shortest_path_m)]
    solvable = [r for r in planned if math.isfinite(r.shortest_path_m)]
    spl = [
        (r.shortest_path_m / max(r.path_length_m, r.shortest_path_m)) if r.success else 0.0
        for r in solvable
    ]
    return {
        "episodes": n,
        "success_rate": len(wins) / n if n else float("nan"),
        "success_low": low,
        "success_high": high,
        "collision_rate": sum(r.collision for r in results) / n if n else float("nan"),
        "timeout_rate": sum(r.timeout for r in results) / n if n else float("nan"),
        "mean_time_s": time_mean,
        "time_low_s": time_low,
        "time_high_s": time_high,
        "mean_path_length_m": path_mean,
        "mean_min_clearance_m": float(np.mean(clearances)) if clearances else float("nan"),
        "min_clearance_m": float(np.min(clearances)) if clearances else float("nan"),
        "solvable_rate": len(solvable) / len(planned) if planned else float("nan"),
        "spl": float(np.mean(spl)) if spl else float("nan"),
    }


def evaluate_agents(
    agents: Sequence[Agent],
    conds: Sequence[Condition],
    episodes: int,
    base_env: dict[str, Any],
    env_name: str = "IndoorNav-v0",
    progress: Callable[[Agent, Condition], None] | None = None,
    spl: bool = True,
) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Evaluate every agent on every condition with the same held-out seeds; returns
    ``(episode_rows, summary_rows)`` (one row per episode / per agent and condition). With
    ``spl``, the oracle plans every scenario once (faults and noise do not change scenarios)."""
    from dataclasses import replace

    seeds = evaluation_seeds(episodes)
    episode_rows: list[dict[str, Any]] = []
    summary_rows: list[dict[str, Any]] = []
    shortest: dict[int, list[float]] = {}
    static = plans_on_static_map(env_name)  # else SPL is not applicable (moving obstacles)
    for agent in agents:
        for cond in conds:
            if progress is not None:
                progress(agent, cond)
            params = cond.env_params(base_env)
            results = run_episodes(agent.controller, seeds, params, env_name)
            if spl and static:
                if cond.obstacles not in shortest:
                    shortest[cond.obstacles] = shortest_paths(seeds, params)
                results = [
                    replace(r, shortest_path_m=d)
                    for r, d in zip(results, shortest[cond.obstacles], strict=True)
                ]
            ident = {
                "algo": agent.algo,
                "seed": agent.seed,
                "run_id": agent.run_id,
                "obstacles": cond.obstacles,
                "fault": cond.fault,
                "fault_prob": cond.fault_prob,
                "sensor_noise": cond.sensor_noise,
            }
            for r in results:
                episode_rows.append(
                    {
                        **ident,
                        "scenario_seed": r.seed,
                        "success": r.success,
                        "collision": r.collision,
                        "timeout": r.timeout,
                        "steps": r.steps,
                        "time_s": r.time_s,
                        "path_length_m": r.path_length_m,
                        "start_goal_distance_m": r.start_goal_distance_m,
                        "min_clearance_m": r.min_clearance_m,
                        "shortest_path_m": r.shortest_path_m,
                        "return": r.episode_return,
                    }
                )
            summary_rows.append({**ident, **summarize(results), "spl_applicable": static})
    return episode_rows, summary_rows


def plans_on_static_map(env_name: str) -> bool:
    """Whether the oracle's static-map plan (and so SPL) applies to ``env_name``: only in
    IndoorNav-v0, whose obstacles do not move."""
    from navbench.envs import STATIC_WORLD, resolve

    return resolve(env_name) == STATIC_WORLD


def shortest_paths(seeds: Sequence[int], env_params: dict[str, Any]) -> list[float]:
    """The oracle's shortest path length (m) of each seeded scenario (inf: unsolvable)."""
    from navbench.agents.baselines.oracle import plan_path
    from navbench.envs import IndoorNavConfig, IndoorNavVectorEnv

    env = IndoorNavVectorEnv(num_envs=len(seeds), **env_params)
    env.reset(seed=[int(s) for s in seeds])
    config = IndoorNavConfig(**env_params)
    core = env.core
    return [
        plan_path(core.obstacles[i], core.start[i], core.goal[i], config).length_m
        for i in range(len(seeds))
    ]


def write_csvs(
    folder: Path, episode_rows: list[dict[str, Any]], summary_rows: list[dict[str, Any]]
) -> list[Path]:
    """Write ``episodes.csv`` and ``summary.csv`` into ``folder`` (atomically); returns paths."""
    import pandas as pd

    from navbench.atomic import atomic_write_text

    return [
        atomic_write_text(folder / "episodes.csv", pd.DataFrame(episode_rows).to_csv(index=False)),
        atomic_write_text(folder / "summary.csv", pd.DataFrame(summary_rows).to_csv(index=False)),
    ]
