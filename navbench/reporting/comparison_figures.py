"""The comparisons' figures: success versus replay noise (one curve per algorithm and setup,
with 95 % intervals, one panel per obstacle count) and a performance profile per row (the
fraction of seeds above each success level, rliable's kind, with its band)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from navbench.evaluation.conditions import Condition, place_name
from navbench.reporting.comparisons import mean_success, performance_profile, scope_of
from navbench.reporting.outcomes import RowOutcomes
from navbench.reporting.plots import save_figure

#: A curve needs at least this many noise levels (a pair is a comparison, not a curve).
MIN_LEVELS = 3


def noise_curves(rows: Sequence[RowOutcomes]) -> dict[str, list[RowOutcomes]]:
    """Rows grouped into replay-noise curves: one per algorithm (without ``dl-``), training
    setup and what the noise perturbs (the row without noise starts each of its setup's
    curves) with at least :data:`MIN_LEVELS` noise levels, each sorted by noise; the key is the
    algorithm, then what the noise perturbs where it is not every component (``td3
    rays-clipped``), with the setup when one such name has several curves."""
    kinds = {(r.base, r.setup): set() for r in rows if r.setup}
    for row in rows:
        if row.setup and row.replay_noise > 0:
            kinds[(row.base, row.setup)].add(row.replay_noise_kind)
    groups: dict[tuple[str, str, str], dict[float, RowOutcomes]] = {}
    for row in rows:
        if not row.setup:
            continue
        mine = kinds[(row.base, row.setup)] if row.replay_noise == 0 else {row.replay_noise_kind}
        for kind in mine:
            groups.setdefault((row.base, kind, row.setup), {}).setdefault(row.replay_noise, row)
    kept = {k: v for k, v in groups.items() if len(v) >= MIN_LEVELS}
    names = {key: f"{key[0]} {key[1]}".strip() for key in kept}
    taken = list(names.values())
    return {
        (name if taken.count(name) == 1 else f"{name} ({key[2]})"): [
            kept[key][n] for n in sorted(kept[key])
        ]
        for key, name in sorted(names.items())
    }


def clean_conditions(rows: Sequence[RowOutcomes]) -> list[Condition]:
    """The clean conditions (no fault, no sensor noise) every one of ``rows`` holds, by
    obstacle count."""
    shared = set.intersection(*(set(r.conditions) for r in rows)) if rows else set()
    return sorted(Condition(*c) for c in shared if scope_of(c) == "clean")


def noise_curve_figure(curves: dict[str, list[RowOutcomes]]) -> Any:
    """Success (%) against replay-noise std, mean over seeds with 95 % intervals (seeds, then
    scenarios, resampled), one panel per clean obstacle count, the legend below the panels;
    returns the figure."""
    from matplotlib.figure import Figure

    every = [row for curve in curves.values() for row in curve]
    conds = clean_conditions(every)
    width = max(6.5, 4.0 * len(conds))  # the title fits one panel too
    fig = Figure(figsize=(width, 4.6), dpi=110, layout="constrained")
    axes = fig.subplots(1, max(1, len(conds)), squeeze=False)[0]
    for ax, cond in zip(axes, conds, strict=False):
        for name, curve in curves.items():
            noise = np.array([row.replay_noise for row in curve])
            cells = [mean_success(row, cond) for row in curve]
            mean = np.array([c.value for c in cells])
            errors = np.array([[c.value - c.low for c in cells], [c.high - c.value for c in cells]])
            seeds = sorted({len(row.conditions[cond]) for row in curve})
            shown = "/".join(str(s) for s in seeds)
            ax.errorbar(
                noise, mean, yerr=errors, marker="o", capsize=3, label=f"{name} ({shown} seeds)"
            )
        ax.set_title(place_name(cond.place))
        ax.set_xlabel("replay noise std")
        ax.set_ylabel("success (%)")
        ax.grid(alpha=0.3)
    handles, labels = axes[0].get_legend_handles_labels()
    if handles:  # below the panels, over none of their curves
        fig.legend(
            handles, labels, loc="outside lower center", ncol=min(3, len(handles)), fontsize=8
        )
    fig.suptitle("Success versus replay noise (held-out scenarios, 95 % intervals)")
    return fig


def profile_figure(rows: Sequence[RowOutcomes], cond: Condition) -> Any:
    """The performance profile of each row in ``cond``: the fraction of its seeds whose success
    exceeds each level, with a 95 % band, the legend beside the axes; returns the figure."""
    from matplotlib.figure import Figure

    cond = Condition(*cond)  # a plain tuple too
    levels = np.linspace(0.0, 1.0, 201)
    fig = Figure(figsize=(7.0, 4.5), dpi=110, layout="constrained")
    ax = fig.add_subplot()
    for row in rows:
        point, low, high = performance_profile(row, cond, levels)
        line = ax.step(
            100 * levels,
            point,
            where="post",
            label=f"{row.label} ({len(row.conditions[cond])} seeds)",
        )
        ax.fill_between(100 * levels, low, high, step="post", alpha=0.15, color=line[0].get_color())
    ax.set_xlabel("success rate level (%)")
    ax.set_ylabel("fraction of seeds above")
    ax.set_title(f"Performance profile at {place_name(cond.place)} (held-out scenarios)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))  # beside, over nothing
    return fig


def write_comparison_figures(
    rows: Sequence[RowOutcomes], out: Path, profile_obstacles: int | None = None
) -> list[Path]:
    """The noise-curve figure (when there is a curve) and the performance profile at
    ``profile_obstacles`` (of the trained rows evaluated there, replay noise 0 or the DL
    default; None: :func:`profile_count`) into ``out``; returns the files."""
    files = []
    curves = noise_curves(rows)
    if curves and clean_conditions([r for c in curves.values() for r in c]):
        files.append(save_figure(noise_curve_figure(curves), out / "replay_noise.png"))
    cond, profiled, _ = profile_selection(rows, profile_obstacles)
    if profiled:
        path = out / f"performance_profile_{cond[0]}.png"
        files.append(save_figure(profile_figure(profiled, cond), path))
    return files


def profile_selection(
    rows: Sequence[RowOutcomes], profile_obstacles: int | None = None
) -> tuple[tuple, list[RowOutcomes], list[str]]:
    """The performance profile's clean condition (at ``profile_obstacles``; None:
    :func:`profile_count`), the rows it draws -- one line per algorithm: trained rows at no
    replay noise or the DL default (the noise curve's other levels are its figure's) -- and
    the labels of such rows it leaves out, not evaluated there."""
    candidates = [row for row in rows if row.setup and "-noise" not in row.variant]
    count = profile_obstacles if profile_obstacles is not None else profile_count(candidates)
    cond = (count, "none", 0.0, 0.0)
    drawn = [row for row in candidates if cond in row.conditions]
    return cond, drawn, [row.label for row in candidates if cond not in row.conditions]


def profile_count(rows: Sequence[RowOutcomes]) -> int:
    """The obstacle count of the performance profile: the paper's 200 where a row was
    evaluated there clean, else the largest clean count of a lattice room the rows were
    evaluated at (a small room's), else 200 (a map world's rows: none drawn)."""
    counts = {c[0] for row in rows for c in row.conditions if _clean_lattice(c)}
    return 200 if 200 in counts or not counts else max(counts)


def _clean_lattice(cond: tuple) -> bool:
    """Whether a condition (a plain tuple or a Condition) is clean and in no map."""
    return tuple(cond[1:4]) == ("none", 0.0, 0.0) and not (len(cond) > 4 and cond[4])
