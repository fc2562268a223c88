"""Evaluation conditions and the evaluation of many agents on them.

A condition is one scenario family (obstacle count, fault mode and probability, sensor noise,
and in a map world the map);
every agent plays the same held-out scenario seeds in every condition, so results pair up
across agents and conditions. Per condition the statistics are the success rate with a Wilson
95 % interval, collision and timeout rates, completion time, path length, clearance and SPL.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

from navbench.envs.mapworld.names import (  # noqa: F401 (re-exported: here until 2026-12-25)
    legacy_map_label,
    legacy_renames,
    map_label,
)
from navbench.evaluation.episodes import Controller, run_episodes
from navbench.evaluation.metrics import summarize
from navbench.evaluation.seeds import evaluation_seeds

_KEY = re.compile(
    r"^obstacles_(?P<obstacles>\d+)/(?P<fault>[a-z]+)_(?P<prob>[0-9.e+-]+)"
    r"/noise_(?P<noise>[0-9.e+-]+)(?:/map_(?P<map>[A-Za-z0-9_.-]+))?$"
)
#: The place of the conditions pooled over every map a row was evaluated on (the report's).
POOLED = "all maps"


class Condition(NamedTuple):
    """One evaluation scenario family: obstacle count, fault mode/probability, sensor noise,
    and the map (a map world's; its :func:`map_label`, ``""`` in a world without maps).

    A named tuple, so a condition is also the ``(obstacles, fault, fault_prob, sensor_noise)``
    key that reports and ``outcomes.csv`` have always used (with the map after them where there
    is one); its ``repr`` is the plain tuple's (without an empty map), because the report's
    bootstrap streams are seeded from it (the published intervals)."""

    obstacles: int
    fault: str
    fault_prob: float
    sensor_noise: float
    map: str = ""

    def __repr__(self) -> str:
        return tuple.__repr__(self if self.map else self[:4])

    # Without a map a condition is its four-tuple: equal to it and hashed as it, so keys
    # written as plain tuples (navbench 0.2's, a user's) still find it.
    def __eq__(self, other: object) -> bool:
        return _plain(self) == (_plain(other) if isinstance(other, tuple) else other)

    def __ne__(self, other: object) -> bool:
        return not self == other

    def __hash__(self) -> int:
        return hash(_plain(self))

    @property
    def place(self) -> int | str:
        """Where the condition plays: its map (a map world), else its obstacle count; the
        report's columns."""
        return self.map or self.obstacles

    @property
    def clean(self) -> bool:
        """Whether no fault and no sensor noise apply (Tables 2 and 3, the SPL table)."""
        return self.fault_prob == 0.0 and self.sensor_noise == 0.0

    def normalised(self) -> Condition:
        """The same condition with a fault at probability 0 written as no fault (``none``)."""
        if self.fault != "none" and self.fault_prob == 0.0:
            return Condition(self.obstacles, "none", 0.0, self.sensor_noise, self.map)
        return self

    @property
    def label(self) -> str:
        """The condition as people write it: ``12 obst.``, ``150 obst., runaway 0.1``,
        ``150 obst., noise 0.05`` (a fault at probability 0 is no fault)."""
        return self.described()

    def described(self, noise: str = "noise") -> str:
        """:attr:`label` with the sensor noise called ``noise`` (``sensor noise`` in the
        comparisons' tables)."""
        parts = [self.map if self.map else f"{self.obstacles} obst."]
        if self.fault != "none" and self.fault_prob > 0:
            parts.append(f"{self.fault} {self.fault_prob:g}")
        if self.sensor_noise > 0:
            parts.append(f"{noise} {self.sensor_noise:g}")
        return ", ".join(parts)

    @property
    def key(self) -> str:
        """A metric-name-safe label, e.g. ``obstacles_150/delay_0.1/noise_0`` (read back by
        :meth:`from_key`)."""
        fault = f"{self.fault}_{self.fault_prob:g}"
        where = f"/map_{self.map}" if self.map else ""
        return f"obstacles_{self.obstacles}/{fault}/noise_{self.sensor_noise:g}{where}"

    def metric(self, statistic: str) -> str:
        """The MLflow metric name of ``statistic`` in this condition:
        ``eval/<key>/<statistic>`` (read back by :func:`parse_metric`)."""
        return f"eval/{self.key}/{statistic}"

    @classmethod
    def of_row(cls, row: dict[str, Any]) -> Condition:
        """The condition of an evaluation's episode or summary row (its ``obstacles``,
        ``fault``, ``fault_prob``, ``sensor_noise`` and, on a map, ``map``)."""
        where = (row["obstacles"], row["fault"], row["fault_prob"], row["sensor_noise"])
        return cls(*where, row.get("map", ""))

    @classmethod
    def from_key(cls, key: str) -> Condition | None:
        """The condition whose :attr:`key` is ``key`` (None if it is not one)."""
        match = _KEY.match(key)
        if match is None:
            return None
        return cls(
            int(match["obstacles"]),
            match["fault"],
            float(match["prob"]),
            float(match["noise"]),
            match["map"] or "",
        )

    def env_params(self, base: dict[str, Any], env_name: str | None = None) -> dict[str, Any]:
        """``base`` env parameters with this condition applied; with ``env_name``, without the
        condition keywords that world does not take
        (:func:`~navbench.envs.features.condition_params`)."""
        fault = self.fault if self.fault_prob > 0 else "none"
        params = {
            **base,
            "n_obstacles": self.obstacles,
            "action_fault": fault,
            "action_fault_prob": self.fault_prob if fault != "none" else 0.0,
            "sensor_noise_std": self.sensor_noise,
        }
        if self.map:
            params["map"] = map_entry(base.get("map"), self.map)
        if env_name is None:
            return params
        from navbench.envs.features import condition_params

        return condition_params(env_name, params)


def _plain(cond: tuple[Any, ...]) -> tuple[Any, ...]:
    """A condition as a plain tuple: its four fields where it has no map."""
    return tuple(cond[:4]) if len(cond) == 5 and not cond[4] else tuple(cond)


def place_name(place: int | str) -> str:
    """A condition's :attr:`~Condition.place` as a column says it: ``150 obstacles``, or the
    map's name."""
    return f"{place} obstacles" if isinstance(place, int) else str(place)


def place_order(place: int | str) -> tuple[int, int, str]:
    """A sort key of places: obstacle counts in order, then maps by name, the pooled last."""
    if isinstance(place, int):
        return (0, place, "")
    return (2, 0, place) if place == POOLED else (1, 0, place)


def map_entry(maps: Any, label: str) -> str:
    """The entry of ``maps`` (a map world's ``map`` parameter: one entry or a list) whose
    :func:`map_label` is ``label``; ``ValueError`` if none is."""
    entries = [maps] if isinstance(maps, str) else list(maps or ())
    for entry in entries:
        if map_label(entry) == label:
            return str(entry)
    legacy = [e for e in entries if legacy_map_label(e) == label]
    if len(legacy) == 1:  # a map named as evaluations logged before 2026-12-25 named it
        return str(legacy[0])
    raise ValueError(f"map {label!r}: not one of this world's maps ({', '.join(entries)})")


def with_maps(conds: Sequence[Condition], maps: Any) -> list[Condition]:
    """Each condition once per map of ``maps`` (a map world's ``map`` parameter); ``ValueError``
    when two maps have the same name."""
    entries = [maps] if isinstance(maps, str) else list(maps)
    labels = [map_label(e) for e in entries]
    if len(set(labels)) != len(labels):
        raise ValueError(
            f"--maps: two maps share a name ({', '.join(entries)}); rename one file"
            " (a map.yaml: its folder)"
        )
    return [c._replace(map=label) for c in conds for label in labels]


def parse_metric(name: str) -> tuple[Condition, str] | None:
    """``(condition, statistic)`` of an evaluation metric name written by
    :meth:`Condition.metric` (None for any other metric)."""
    head, _, statistic = name.rpartition("/")
    if not head.startswith("eval/") or not statistic:
        return None
    condition = Condition.from_key(head.removeprefix("eval/"))
    return None if condition is None else (condition, statistic)


def evaluation_metrics(metrics: dict[str, float]) -> dict[Condition, dict[str, float]]:
    """A run's evaluation statistics by :class:`Condition`: the metrics
    :meth:`Condition.metric` names; other metrics are left out."""
    per_condition: dict[Condition, dict[str, float]] = {}
    for key, value in metrics.items():
        parsed = parse_metric(key)
        if parsed is not None:
            cond, statistic = parsed
            per_condition.setdefault(cond, {})[statistic] = value
    return per_condition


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


#: What :func:`parse_conditions` calls its inputs in an error: ``navbench evaluate``'s options.
OPTION_NAMES = {
    "obstacles": "--obstacles",
    "fault": "--fault",
    "fault_probs": "--fault-probs",
    "sensor_noise": "--sensor-noise",
}


def parse_conditions(
    obstacles: str,
    fault: str,
    fault_probs: str,
    sensor_noise: str,
    names: dict[str, str] = OPTION_NAMES,
) -> list[Condition]:
    """The conditions of ``navbench evaluate``'s options (comma-separated lists, e.g.
    ``"100,150"``, ``"runaway"``, ``"0,0.1"``, ``"0"``); ``ValueError`` naming the input as
    ``names`` calls it (the options by default)."""
    from navbench.spec import parse_float_list, parse_int_list
    from navbench.spec.conditions import FAULTS, check_condition_values

    if fault not in FAULTS:
        raise ValueError(f"{names['fault']}: must be none, delay or runaway, got {fault!r}")
    counts = parse_int_list(obstacles, names["obstacles"])
    probs = parse_float_list(fault_probs, names["fault_probs"])
    noises = parse_float_list(sensor_noise, names["sensor_noise"])
    check_condition_values(fault, probs, noises, names)
    return conditions(counts, fault, probs, noises)


def plan_conditions(plan: Any) -> list[Condition]:
    """The conditions of an ``eval:`` section (its obstacle counts x fault probabilities x
    sensor-noise stds); ``ValueError`` naming the section's field when they do not make
    sense."""
    return parse_conditions(
        listed(plan.obstacles),
        plan.fault,
        listed(plan.fault_probs),
        listed(plan.sensor_noise),
        {name: name for name in OPTION_NAMES},
    )


def listed(values: list[Any]) -> str:
    """Values as ``navbench evaluate``'s comma-separated options write them (``0.1,0.2``)."""
    return ",".join(f"{v:g}" if isinstance(v, float) else str(v) for v in values)


@dataclass(frozen=True)
class Agent:
    """Something to evaluate: a controller with its algorithm, seed and MLflow run (if any)."""

    algo: str
    seed: int | None
    controller: Controller
    run_id: str | None = None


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
    seeds = evaluation_seeds(episodes)
    episode_rows: list[dict[str, Any]] = []
    summary_rows: list[dict[str, Any]] = []
    shortest: dict[int | str, list[float]] = {}
    static = plans_on_static_map(env_name)  # else SPL is not applicable (moving obstacles)
    for agent in agents:
        for cond in conds:
            if progress is not None:
                progress(agent, cond)
            params = cond.env_params(base_env, env_name)
            plans = None
            if spl and static:
                if cond.place not in shortest:
                    shortest[cond.place] = shortest_paths(seeds, params, env_name)
                plans = shortest[cond.place]
            results = run_episodes(agent.controller, seeds, params, env_name, plans)
            ident = {
                "algo": agent.algo,
                "seed": agent.seed,
                "run_id": agent.run_id,
                "obstacles": cond.obstacles,
                "fault": cond.fault,
                "fault_prob": cond.fault_prob,
                "sensor_noise": cond.sensor_noise,
                **({"map": cond.map} if cond.map else {}),
            }
            episode_rows += [{**ident, **r.row()} for r in results]
            summary_rows.append({**ident, **summarize(results), "spl_applicable": static})
    return episode_rows, summary_rows


def plans_on_static_map(env_name: str) -> bool:
    """Whether the oracle's static-map plan (and so SPL) applies to ``env_name``: whether the
    world declares a static map (:class:`~navbench.envs.features.WorldFeatures`)."""
    from navbench.envs.features import world_features

    return world_features(env_name).static_map


def shortest_paths(
    seeds: Sequence[int], env_params: dict[str, Any], env_name: str = "navbench/IndoorNav-v0"
) -> list[float]:
    """The oracle's shortest path length (m) of each seeded scenario of the world
    ``env_name`` (inf: unsolvable), planned on its static map with its own config."""
    from navbench.agents.baselines.oracle import plan_for
    from navbench.envs import make

    env = make(env_name, num_envs=len(seeds), autoreset_mode="Disabled", **env_params)
    env.reset(seed=[int(s) for s in seeds])
    core, config = env.core, env.config
    return [plan_for(core, i, config, 0.25, 0.0).length_m for i in range(len(seeds))]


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
