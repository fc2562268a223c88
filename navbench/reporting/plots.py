"""Pictures of IndoorNav episodes (the style of the paper's Figure 9), drawn with matplotlib.

Matplotlib is imported inside the functions and only its object-oriented API is used (no
pyplot state), so drawing works headless and in threads.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from navbench.atomic import atomic_write_bytes
from navbench.envs.drawing import draw_pedestrians, draw_scene, render_scene
from navbench.envs.trace import EpisodeTrace

__all__ = [
    "EpisodeTrace",
    "draw_pedestrians",
    "draw_scene",
    "render_scene",
    "save_episode_png",
]

if TYPE_CHECKING:
    from navbench.envs.config import IndoorNavConfig


#: Space between the map's colour bar (its "speed (m/s)" label) and the speed panel, as a
#: fraction of the mean panel width (constrained layout's ``wspace``; its default, 0.02, left
#: the two "speed (m/s)" labels side by side).
PANEL_SPACE = 0.1


def episode_figure(config: IndoorNavConfig, trace: EpisodeTrace, title: str = "") -> Any:
    """A two-panel figure (returned, not saved): the map with the path coloured by speed, its
    legend in a row above the map (over no obstacle, marker or path) and its colour bar at a
    distance from the second panel, speed versus time."""
    from matplotlib.figure import Figure
    from matplotlib.layout_engine import ConstrainedLayoutEngine

    layout = ConstrainedLayoutEngine(wspace=PANEL_SPACE)
    fig = Figure(figsize=(12.0, 5.2), dpi=110, layout=layout)
    grid = fig.add_gridspec(1, 2, width_ratios=[1.25, 1.0])
    ax_map = fig.add_subplot(grid[0])
    draw_scene(ax_map, config, trace)
    handles, _ = ax_map.get_legend_handles_labels()
    ax_map.legend(  # outside the axes, in a row above them: it covers none of the map
        loc="lower center",
        bbox_to_anchor=(0.5, 1.01),
        ncol=max(1, len(handles)),
        fontsize=8,
        frameon=False,
    )
    ax_speed = fig.add_subplot(grid[1])
    times = np.arange(len(trace.speeds)) * trace.dt
    ax_speed.plot(times, trace.speeds, color="#1f77b4")
    ax_speed.set_xlabel("time (s)")
    ax_speed.set_ylabel("speed (m/s)")
    ax_speed.set_ylim(0, config.max_speed * 1.05)
    ax_speed.grid(alpha=0.3)
    ax_speed.set_title("speed profile")
    if title or trace.outcome:
        fig.suptitle(" - ".join(t for t in (title, trace.outcome) if t))
    return fig


def save_episode_png(
    path: str | Path, config: IndoorNavConfig, trace: EpisodeTrace, title: str = ""
) -> Path:
    """Write :func:`episode_figure` to ``path`` as a PNG (atomically); returns the path."""
    return save_figure(episode_figure(config, trace, title), path)


def rolling_mean(values: NDArray[np.float64], window: int) -> NDArray[np.float64]:
    """Trailing mean over up to ``window`` values (shorter at the start)."""
    values = np.asarray(values, dtype=np.float64)
    if values.size == 0:
        return values
    sums = np.cumsum(np.concatenate([[0.0], values]))
    idx = np.arange(1, values.size + 1)
    start = np.maximum(idx - window, 0)
    return (sums[idx] - sums[start]) / (idx - start)


def training_curves_figure(
    curves: dict[str, list[tuple[NDArray[np.float64], NDArray[np.float64]]]],
    ylabel: str,
    title: str,
    window: int = 100,
    scale: float = 1.0,
) -> Any:
    """Mean (line) and min-max band (shade) over seeds of each run's rolling-mean curve.

    ``curves[label]`` holds one ``(episodes, values)`` pair per seed; curves are cut to the
    shortest seed so that the mean is over all seeds at every episode.
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10.0, 4.5), dpi=110, layout="constrained")
    ax = fig.add_subplot()
    for k, (label, seeds) in enumerate(curves.items()):
        length = min(len(v) for _, v in seeds)
        if length == 0:
            continue
        smooth = np.stack([rolling_mean(v[:length], window) * scale for _, v in seeds])
        episodes = seeds[0][0][:length]
        seeds_text = f"{len(seeds)} seed" + ("s" if len(seeds) > 1 else "")
        color, style = curve_style(k)
        mean = smooth.mean(axis=0)
        line = ax.plot(
            episodes, mean, color=color, linestyle=style, label=f"{label} ({seeds_text})"
        )[0]
        ax.fill_between(
            episodes,
            smooth.min(axis=0),
            smooth.max(axis=0),
            color=line.get_color(),
            alpha=0.2,
            linewidth=0,
        )
    ax.set_xlabel("training episode")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))  # beside, over nothing
    return fig


#: Line styles, taken in turn curve by curve.
LINE_STYLES = ("-", "--", ":", "-.")


def curve_style(k: int) -> tuple[str, str]:
    """Colour and line style of curve ``k``: the ten colours of ``tab10`` and the line styles
    in turn, shifted by one for each ten curves, so neighbours differ in both (in grey print
    too) and 40 curves look different (a report of many rows had two runs in one blue)."""
    return f"C{k % 10}", LINE_STYLES[(k + k // 10) % len(LINE_STYLES)]


def save_figure(fig: Any, path: str | Path) -> Path:
    """Write a matplotlib figure to ``path`` as PNG, atomically; returns the path."""
    import io

    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    return atomic_write_bytes(path, buffer.getvalue())
