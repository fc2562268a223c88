"""The report's figures: which row the trajectories show, and legends and the colour bar that
cover or crowd nothing (measured with matplotlib's renderer, not by comparing images)."""

import numpy as np
import pytest

from navbench.evaluation.conditions import Condition
from navbench.reporting.tables import ReportRow, SeedResult

CLEAN_200 = Condition(200, "none", 0.0, 0.0)


def _row(label, kind="train", **rates_at):
    """A row with one seed per ``rates_at`` entry ``obstacles_<n>=(success, collisions)``."""
    row = ReportRow(label, "td3", f"run-{label}", kind)
    seed = "0" if kind == "train" else "-"
    for key, (success, collisions) in rates_at.items():
        stats = {"success_rate": success, "collision_rate": collisions, "episodes": 50.0}
        cond = Condition(int(key.split("_")[1]), "none", 0.0, 0.0)
        row.conditions[cond] = [SeedResult(f"seed-{label}", seed, stats)]
    return row


def test_the_trajectories_are_the_best_rows_not_the_first_alphabetically():
    from navbench.reporting.figures import trajectory_row

    weak = _row("a-train", obstacles_100=(0.4, 0.5), obstacles_200=(0.2, 0.7))
    strong = _row("b-train", obstacles_100=(0.9, 0.1), obstacles_200=(0.7, 0.2))
    baseline = _row("c-reactive", kind="baseline", obstacles_100=(1.0, 0.0))
    assert trajectory_row([weak, strong, baseline]) is strong  # a baseline has no policy
    # a tie in success goes to fewer collisions, then to the label
    careful = _row("z-train", obstacles_100=(0.9, 0.0), obstacles_200=(0.7, 0.1))
    assert trajectory_row([weak, strong, careful]) is careful
    twin = _row("a-twin", obstacles_100=(0.9, 0.0), obstacles_200=(0.7, 0.1))
    assert trajectory_row([careful, twin]) is twin and trajectory_row([twin, careful]) is twin
    # rows are ranked where all were evaluated, not on an easy count only one of them played
    easy = _row("easy-train", obstacles_50=(1.0, 0.0), obstacles_200=(0.3, 0.6))
    assert trajectory_row([easy, strong]) is strong
    assert trajectory_row([baseline]) is None


def test_a_named_trajectory_row_is_drawn_and_an_unknown_name_lists_the_choices():
    from navbench.reporting.figures import trajectory_note, trajectory_row

    weak = _row("a-train", obstacles_100=(0.4, 0.5))
    strong = _row("b-train [1a2b3c4d]", obstacles_100=(0.9, 0.1))
    baseline = _row("c-reactive", kind="baseline", obstacles_100=(1.0, 0.0))
    rows = [weak, strong, baseline]
    assert trajectory_row(rows, "a-train") is weak
    assert trajectory_row(rows, "b-train [1a2b3c4d]") is strong  # the label the tables print
    for name in ("nope", "c-reactive"):
        with pytest.raises(ValueError) as error:
            trajectory_row(rows, name)
        message = str(error.value)
        assert message.startswith("--trajectory-row:") and "\n" not in message
        assert "'a-train'" in message and "'b-train [1a2b3c4d]'" in message
        assert "'c-reactive'" not in message.split("choose one of:")[1]
    assert "row b-train [1a2b3c4d] (seed 0), the trained row with the highest success" in (
        trajectory_note(rows)
    )
    assert "90.0 % success, 10.0 % collisions" in trajectory_note(rows)
    assert "row a-train (seed 0), named with `--trajectory-row`" in trajectory_note(rows, "a-train")


def test_write_figures_draws_the_best_rows_trajectories(tmp_path, monkeypatch):
    """The wiring: write_figures hands the best row (or the named one) to the drawing."""
    from types import SimpleNamespace

    from navbench.reporting import figures

    drawn = []
    monkeypatch.setattr(
        figures,
        "trajectory_figures",
        lambda tracker, row, out, why="": drawn.append((row.label, why)) or [],
    )
    history = [SimpleNamespace(step=k, value=0.5) for k in range(3)]
    tracker = SimpleNamespace(metric_history=lambda run_id, key: history)
    rows = [_row("a-train", obstacles_100=(0.4, 0.5)), _row("b-train", obstacles_100=(0.9, 0.1))]
    figures.write_figures(tracker, rows, tmp_path)
    figures.write_figures(tracker, rows, tmp_path, trajectory="a-train")
    assert drawn == [("b-train", "best success"), ("a-train", "named with --trajectory-row")]


def _episode_figure(start=(55.0, 55.0)):
    """The trajectory figure of a path from ``start`` (under the old legend's corner) through
    a room of cylinders, drawn by the Agg renderer; returns (figure, renderer, start in px)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from navbench.envs import IndoorNavConfig
    from navbench.envs.trace import EpisodeTrace
    from navbench.reporting.plots import episode_figure

    config = IndoorNavConfig()
    grid = np.arange(1.5, 60.0, 3.0)
    obstacles = np.array([(x, y) for x in grid for y in grid])[::3]
    path = np.linspace(start, (5.0, 5.0), 40)
    speeds = np.linspace(0.0, config.max_speed, 40)
    trace = EpisodeTrace(obstacles, np.array(start), path[-1], path, speeds, "success")
    fig = episode_figure(config, trace, "row b-train (best success), seed 0, 150 obstacles")
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    ax_map = fig.axes[0]
    return fig, canvas.get_renderer(), ax_map.transData.transform(start)


def _overlap(a, b) -> bool:
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


def test_the_map_legend_covers_no_obstacle_marker_or_path():
    fig, renderer, start = _episode_figure()
    ax_map, colorbar, ax_speed = fig.axes
    legend = ax_map.get_legend().get_window_extent(renderer)
    assert not _overlap(legend, ax_map.get_window_extent(renderer))  # the map's data area
    assert not legend.contains(*start)
    for other in (colorbar, ax_speed):
        assert not _overlap(legend, other.get_tightbbox(renderer))
    assert legend.y1 <= fig.bbox.y1 and legend.x0 >= 0  # and it is in the picture


def test_the_colour_bar_label_leaves_room_for_the_speed_axis():
    fig, renderer, _ = _episode_figure()
    _, colorbar, ax_speed = fig.axes
    label = colorbar.yaxis.label
    assert label.get_text() == "speed (m/s)" and label.get_window_extent(renderer).width > 0
    gap = ax_speed.get_tightbbox(renderer).x0 - colorbar.get_tightbbox(renderer).x1
    assert gap >= 0.25 * fig.dpi  # a quarter inch (it was 13 px: "speed (m/s) speed (m/s)")


def _outcomes(label, noise, wins):
    from navbench.reporting.outcomes import RowOutcomes

    row = RowOutcomes(label, "td3", "td3", noise, "s")
    row.conditions[CLEAN_200] = {
        str(k): "S" * (wins + 5 * k) + "C" * (100 - wins - 5 * k) for k in range(3)
    }
    row.first[CLEAN_200] = 1_000_000_000
    return row


def test_the_comparison_figures_legends_cover_no_curve():
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from navbench.reporting.comparison_figures import noise_curve_figure, profile_figure

    rows = [_outcomes(f"td3-noise{n}", n, 90 - int(100 * n)) for n in (0.0, 0.1, 0.2)]
    for fig in (noise_curve_figure({"td3": rows}), profile_figure(rows, CLEAN_200)):
        canvas = FigureCanvasAgg(fig)
        canvas.draw()
        renderer = canvas.get_renderer()
        legends = fig.legends + [ax.get_legend() for ax in fig.axes if ax.get_legend()]
        assert len(legends) == 1
        legend = legends[0].get_window_extent(renderer)
        for ax in fig.axes:
            assert not _overlap(legend, ax.get_window_extent(renderer))


def test_each_training_curve_has_its_own_colour_and_line_style():
    """The docs say so; a walk's two curves were both solid (styles changed only after ten)."""
    from itertools import pairwise

    from navbench.reporting.plots import curve_style

    styles = [curve_style(k) for k in range(40)]
    assert len(set(styles)) == 40  # 40 curves told apart
    assert all(a[0] != b[0] and a[1] != b[1] for a, b in pairwise(styles))  # neighbours
