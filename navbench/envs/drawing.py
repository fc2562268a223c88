"""How a world draws its scene: walls, cylinders, start, goal, the path coloured by speed, the
robot and any pedestrians (the style of the paper's Figure 9), with matplotlib's
object-oriented API (no pyplot state: headless and thread-safe). The single env's ``render``
and the report's episode pictures (:mod:`navbench.reporting.plots`) both draw with it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from navbench.envs.trace import EpisodeTrace

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from navbench.envs.config import IndoorNavConfig
    from navbench.envs.mapworld.occupancy import OccupancyMap


def draw_scene(
    ax: Axes,
    config: IndoorNavConfig,
    trace: EpisodeTrace,
    heading: float | None = None,
    colorbar: bool = True,
) -> None:
    """Draw walls, cylinders, start, goal (with its tolerance) and the path coloured by speed."""
    from matplotlib.collections import LineCollection, PatchCollection
    from matplotlib.patches import Circle, Rectangle

    width, height = config.arena_size
    (x0, y0), (x1, y1) = (0.0, 0.0), (width, height)
    occupancy = getattr(config, "occupancy", None)
    if occupancy is not None and trace.map_index is not None:  # a map world: its floor plan
        (x0, y0), (x1, y1) = draw_map(ax, occupancy(trace.map_index))
    else:
        ax.add_patch(Rectangle((0, 0), width, height, fill=False, linewidth=2.0, edgecolor="black"))
    cylinders = [Circle((x, y), config.obstacle_radius) for x, y in trace.obstacles]
    ax.add_collection(
        PatchCollection(cylinders, facecolor="#9a9a9a", edgecolor="#555555", linewidth=0.5)
    )
    ax.add_patch(
        Circle(tuple(trace.goal), config.goal_tolerance, facecolor="#f4c430", alpha=0.5, zorder=3)
    )
    ax.plot(*trace.goal, marker="*", color="#d62728", markersize=14, zorder=4, label="goal")
    ax.plot(*trace.start, marker="o", color="#1f77b4", markersize=8, zorder=4, label="start")
    path = np.asarray(trace.path, dtype=np.float64)
    if len(path) >= 2:
        segments = np.stack([path[:-1], path[1:]], axis=1)
        lines = LineCollection(segments, cmap="viridis", linewidth=2.5, zorder=5)
        lines.set_array(np.asarray(trace.speeds[1:], dtype=np.float64))
        lines.set_clim(0.0, config.max_speed)
        ax.add_collection(lines)
        if colorbar:
            ax.figure.colorbar(lines, ax=ax, fraction=0.046, pad=0.04, label="speed (m/s)")
    if heading is not None and len(path):
        x, y = path[-1]
        ax.add_patch(Circle((x, y), config.robot_radius, color="#2ca02c", zorder=6))
        ax.arrow(
            x,
            y,
            1.5 * np.cos(heading),
            1.5 * np.sin(heading),
            width=0.15,
            color="#2ca02c",
            zorder=6,
        )
    if trace.pedestrians is not None:
        draw_pedestrians(ax, trace.pedestrians, float(getattr(config, "pedestrian_radius", 0.3)))
    ax.set_xlim(x0 - 1, x1 + 1)
    ax.set_ylim(y0 - 1, y1 + 1)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def draw_map(ax: Axes, occupancy: OccupancyMap) -> tuple[tuple[float, float], ...]:
    """An occupancy-grid map as Nav2 tools show it (free white, occupied black, unknown grey)
    in the map frame; returns its lower-left and upper-right corners (m)."""
    shade = np.where(occupancy.grid == 0, 1.0, np.where(occupancy.grid < 0, 0.8, 0.15))
    (ox, oy), (w, h) = occupancy.origin[:2], occupancy.size_m
    ax.imshow(
        shade,
        origin="lower",
        extent=(ox, ox + w, oy, oy + h),
        cmap="gray",
        vmin=0.0,
        vmax=1.0,
        interpolation="nearest",
        zorder=0,
    )
    return (ox, oy), (ox + w, oy + h)


def draw_pedestrians(ax: Axes, walkers: NDArray[np.float64], radius: float) -> None:
    """Pedestrians of a dynamic world: each one's track (``walkers`` is ``(steps + 1, P, 2)``
    in m) as a thin line, and its disc where the episode ended."""
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Circle

    for k in range(walkers.shape[1]):
        ax.plot(walkers[:, k, 0], walkers[:, k, 1], color="#e377c2", linewidth=0.8, alpha=0.6)
    discs = [Circle((x, y), radius) for x, y in walkers[-1]]
    ax.add_collection(
        PatchCollection(discs, facecolor="#e377c2", edgecolor="#8c2d6b", linewidth=0.5, zorder=5)
    )


def render_scene(
    config: IndoorNavConfig, trace: EpisodeTrace, heading: float | None = None, size_px: int = 480
) -> NDArray[np.uint8]:
    """The scene as an RGB image ``(size_px, size_px, 3)`` (uint8)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(size_px / 100, size_px / 100), dpi=100)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_axes((0.08, 0.08, 0.9, 0.9))
    draw_scene(ax, config, trace, heading=heading, colorbar=False)
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3].copy()
