"""Episode videos: an agent's held-out episodes filmed step by step (:func:`film_episodes`)
and drawn frame by frame (:class:`FrameDrawer`): the map or room with its cylinders, the
people, the robot with its rays and heading, the goal, the path so far and a caption (the
scenario, step, time, speed and, at the end, the outcome). :func:`write_video` encodes them
with imageio: MP4 (H.264 through imageio-ffmpeg) or GIF.

An episode of ``steps`` steps makes ``steps + 1`` frames, frame ``k`` the world after step
``k`` (frame 0: the start). The scenarios are navbench evaluate's (robot ``i`` of a batch
seeded ``s`` plays scenario ``s``): a video is the very episode a table counts, in the
evaluation's own batch (``evaluate --videos``) or alone (``navbench render``: a navbench
policy acts alike in a batch of any size, :data:`~navbench.agents.policy.CHUNK_ROWS`; an
outside agent's products may round otherwise in another batch, and its episode end apart
after a long drive).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from navbench.envs.trace import EpisodeTrace

if TYPE_CHECKING:
    from navbench.evaluation.conditions import Agent, Condition
    from navbench.evaluation.targets import EvaluationTarget

#: Formats :func:`write_video` writes, by file suffix.
VIDEO_SUFFIXES = (".mp4", ".gif")
#: The robot's colour in a frame (a green used nowhere else in the picture).
ROBOT_RGB = (0, 200, 0)
#: Frame size (pixels, square; a multiple of 16, as H.264 wants).
FRAME_PX = 640


@dataclass(frozen=True)
class EpisodeFilm:
    """One episode, step by step: its world and path (``trace``: positions ``(steps + 1, 2)``
    m, speeds m/s, pedestrians ``(steps + 1, P, 2)`` m), the headings ``(steps + 1,)`` rad and
    range readings ``(steps + 1, n_rays)`` m, for scenario ``seed``."""

    seed: int
    trace: EpisodeTrace
    heading: NDArray[np.float64]
    readings: NDArray[np.float64]

    @property
    def steps(self) -> int:
        """Steps the episode took."""
        return len(self.heading) - 1


def film_episodes(
    controller: Callable[[NDArray[np.float32]], Any],
    seeds: Sequence[int],
    env_params: dict[str, Any] | None = None,
    env_name: str = "navbench/IndoorNav-v0",
) -> list[EpisodeFilm]:
    """Play scenario ``seeds[i]`` once with ``controller`` as robot ``i`` of one batch (as
    navbench evaluate does) and keep every step; returns the films in the order of
    ``seeds``."""
    from navbench.envs import make

    env = make(env_name, num_envs=len(seeds), autoreset_mode="Disabled", **(env_params or {}))
    obs, _ = env.reset(seed=[int(s) for s in seeds])
    core = env.core
    begin = getattr(controller, "begin", None)  # map-aware controllers (the oracle) plan here
    if begin is not None:
        begin(core)
    worlds = [_world(core, i) for i in range(len(seeds))]
    frames = [_state(core)]
    steps = np.zeros(len(seeds), dtype=np.int64)
    outcome = [""] * len(seeds)
    active = np.ones(len(seeds), dtype=bool)
    while active.any():
        obs, _, terminated, truncated, info = env.step(controller(obs))
        frames.append(_state(core))
        finished = terminated | truncated
        for i in np.flatnonzero(finished & active):
            steps[i] = info["steps"][i]
            outcome[i] = (
                "success" if info["is_success"][i] else "collision" if terminated[i] else "timeout"
            )
        active &= ~finished
        if active.any() and finished.any():  # a throw-away episode keeps the batch going
            obs, _ = env.reset(options={"reset_mask": finished})
    dt = float(env.config.dt)
    env.close()
    return [
        _film(int(seeds[i]), worlds[i], frames, i, int(steps[i]), outcome[i], dt)
        for i in range(len(seeds))
    ]


def _world(core: Any, i: int) -> dict[str, Any]:
    index = getattr(core, "map_index", None)
    return {
        "obstacles": core.obstacles[i].copy(),
        "start": core.position[i].copy(),
        "goal": core.goal[i].copy(),
        "map_index": None if index is None else int(index[i]),
    }


def _state(core: Any) -> dict[str, NDArray[np.float64]]:
    state = {
        "position": core.position.copy(),
        "heading": core.heading.copy(),
        "speed": core.speed.copy(),
        "readings": core.readings.copy(),
    }
    walkers = getattr(core, "ped_position", None)
    if walkers is not None:
        state["pedestrians"] = walkers.copy()
    return state


def _film(
    seed: int,
    world: dict[str, Any],
    frames: list[dict[str, Any]],
    i: int,
    steps: int,
    outcome: str,
    dt: float,
) -> EpisodeFilm:
    kept = frames[: steps + 1]
    walkers = np.stack([f["pedestrians"][i] for f in kept]) if "pedestrians" in kept[0] else None
    trace = EpisodeTrace(
        obstacles=world["obstacles"],
        start=world["start"],
        goal=world["goal"],
        path=np.stack([f["position"][i] for f in kept]),
        speeds=np.array([f["speed"][i] for f in kept]),
        outcome=outcome,
        dt=dt,
        pedestrians=walkers,
        map_index=world["map_index"],
    )
    heading = np.array([f["heading"][i] for f in kept])
    return EpisodeFilm(seed, trace, heading, np.stack([f["readings"][i] for f in kept]))


class FrameDrawer:
    """Draws the frames of one episode (RGB ``(FRAME_PX, FRAME_PX, 3)`` uint8): the scene once,
    then per frame only what moves (matplotlib's blitting, headless)."""

    def __init__(self, config: Any, film: EpisodeFilm, label: str = "") -> None:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.collections import LineCollection
        from matplotlib.figure import Figure

        from navbench.envs.drawing import draw_scene

        self.config, self.film, self.label = config, film, label
        size = FRAME_PX / 100
        self.figure = Figure(figsize=(size, size), dpi=100)
        self.canvas = FigureCanvasAgg(self.figure)
        self.ax = self.figure.add_axes((0.09, 0.07, 0.88, 0.85))
        still = replace(film.trace, path=film.trace.path[:1], speeds=film.trace.speeds[:1])
        draw_scene(self.ax, config, replace(still, pedestrians=None), colorbar=False)
        robot = tuple(c / 255 for c in ROBOT_RGB)
        self.rays = LineCollection([], colors="#ff6b6b", linewidths=0.7, alpha=0.7, animated=True)
        self.ax.add_collection(self.rays)
        (self.path,) = self.ax.plot([], [], color="#1f77b4", linewidth=1.8, animated=True)
        (self.people,) = self.ax.plot(
            [], [], "o", color="#e377c2", markeredgecolor="#8c2d6b", markersize=7, animated=True
        )
        (self.arrow,) = self.ax.plot([], [], color="#006400", linewidth=2.0, animated=True)
        (self.robot,) = self.ax.plot(
            [], [], "o", color=robot, markeredgewidth=0, markersize=9, animated=True, zorder=9
        )
        self.caption = self.figure.text(0.5, 0.955, "", ha="center", fontsize=10, animated=True)
        self.canvas.draw()
        self.background = self.canvas.copy_from_bbox(self.figure.bbox)
        x0, x1 = self.ax.get_xlim()
        self.arrow_m = 0.04 * (x1 - x0)

    def to_pixels(self, xy: NDArray[np.float64]) -> NDArray[np.float64]:
        """Where points ``(n, 2)`` (m) are drawn: ``(n, 2)`` pixel ``(column, row)``, row 0 at
        the top."""
        shown = self.ax.transData.transform(np.atleast_2d(xy))
        return np.column_stack([shown[:, 0], FRAME_PX - shown[:, 1]])

    def frame(self, k: int) -> NDArray[np.uint8]:
        """Frame ``k`` (0 to ``steps``): the world after step ``k`` (0: the start)."""
        film, step = self.film, k
        x, y = film.trace.path[step]
        psi = film.heading[step]
        angles = psi + np.asarray(self.config.ray_angles)
        ends = np.column_stack(
            [x + film.readings[step] * np.cos(angles), y + film.readings[step] * np.sin(angles)]
        )
        self.rays.set_segments([[(x, y), tuple(end)] for end in ends])
        self.path.set_data(film.trace.path[: step + 1, 0], film.trace.path[: step + 1, 1])
        if film.trace.pedestrians is not None:
            walkers = film.trace.pedestrians[step]
            self.people.set_data(walkers[:, 0], walkers[:, 1])
        arrow = (x + self.arrow_m * math.cos(psi), y + self.arrow_m * math.sin(psi))
        self.arrow.set_data([x, arrow[0]], [y, arrow[1]])
        self.robot.set_data([x], [y])
        self.caption.set_text(self._caption(step))
        self.canvas.restore_region(self.background)
        for artist in (self.rays, self.path, self.people, self.arrow, self.robot):
            self.ax.draw_artist(artist)
        self.figure.draw_artist(self.caption)
        self.canvas.blit(self.figure.bbox)
        return np.asarray(self.canvas.buffer_rgba())[..., :3].copy()

    def _caption(self, step: int) -> str:
        film = self.film
        parts = [self.label] if self.label else []
        parts += [
            f"scenario {film.seed}",
            f"step {step}/{film.steps}",
            f"{step * film.trace.dt:.1f} s",
            f"{film.trace.speeds[step]:.2f} m/s",
        ]
        if step == film.steps:
            parts.append(film.trace.outcome.upper())
        return "  |  ".join(parts)

    def frames(self) -> Iterator[NDArray[np.uint8]]:
        """Every frame of the episode, in order: the start, then one per step."""
        for k in range(self.film.steps + 1):
            yield self.frame(k)


def write_video(
    path: str | Path, config: Any, films: Sequence[EpisodeFilm], label: str = "", fps: float = 0
) -> Path:
    """Write ``films`` one after the other to ``path`` (``.mp4`` or ``.gif``) at ``fps`` frames
    per second (0: the world's own pace, one frame per ``dt``); returns the path. The file is
    written in place of any older one only once it is complete."""
    import os
    import tempfile

    import imageio.v3 as iio

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in VIDEO_SUFFIXES:
        raise ValueError(f"--out: a video is .mp4 or .gif, got {path.name}")
    rate = fps or 1.0 / float(config.dt)
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=suffix)
    os.close(handle)
    try:
        drawn = (f for film in films for f in FrameDrawer(config, film, label).frames())
        if suffix == ".gif":  # GIFs are for short clips: their frames are quantized together
            iio.imwrite(name, np.stack(list(drawn)), extension=".gif", duration=1000 / rate, loop=0)
        else:  # MP4 frames stream to the encoder, one at a time
            import imageio.v2

            with imageio.v2.get_writer(
                name, format="FFMPEG", mode="I", fps=rate, codec="libx264", quality=7
            ) as writer:
                for frame in drawn:
                    writer.append_data(frame)
        os.chmod(name, 0o644)
        os.replace(name, path)
    finally:
        Path(name).unlink(missing_ok=True)
    return path


def require_scene(env_name: str, field: str = "env") -> None:
    """``ValueError`` naming ``field`` unless navbench draws ``env_name``'s episodes
    (:class:`~navbench.envs.features.WorldFeatures` ``scene``)."""
    from navbench.envs.features import world_features

    if not world_features(env_name).scene:
        raise ValueError(f"{field}: {env_name} draws no scene (WorldFeatures.scene), so no video")


def render_agent(
    agent: Agent,
    env_name: str,
    env_params: dict[str, Any],
    seeds: Sequence[int],
    out: str | Path,
    fps: float = 0,
) -> tuple[Path, list[EpisodeFilm]]:
    """Film ``agent`` (an :class:`~navbench.evaluation.conditions.Agent`) on scenarios
    ``seeds`` of ``env_name`` with ``env_params`` and write the video ``out``; returns the
    file and the films."""
    from navbench.envs.features import world_env_config

    require_scene(env_name)
    films = film_episodes(agent.controller, seeds, env_params, env_name)
    label = agent.algo if agent.seed is None else f"{agent.algo} seed {agent.seed}"
    config = world_env_config(env_name, env_params)
    return write_video(out, config, films, label, fps), films


def log_videos(
    target: EvaluationTarget,
    conds: Sequence[Condition],
    count: int,
    episodes: int,
    fps: float = 0,
) -> list[str]:
    """Film the first ``count`` held-out episodes of an evaluation of ``episodes`` per agent
    of ``target`` (an :class:`~navbench.evaluation.targets.EvaluationTarget` with a tracker)
    and condition of ``conds``, and log each as an MP4 artifact of its MLflow run
    (``videos/<condition key>/<algo>[_seed<k>]_scenario<seed>.mp4``); returns the artifact
    paths. The whole evaluation batch is played (an outside agent's products may round
    otherwise at other batch sizes), so the videos are the counted episodes exactly."""
    import tempfile

    from navbench.envs.features import world_env_config
    from navbench.envs.seeds import evaluation_seeds

    logged = []
    seeds = evaluation_seeds(max(episodes, count))
    with tempfile.TemporaryDirectory() as tmp:
        for cond in conds:
            params = cond.env_params(target.env_params, target.env_name)
            config = world_env_config(target.env_name, params)
            folder = f"videos/{cond.key}"
            for agent in target.agents:
                films = film_episodes(agent.controller, seeds, params, target.env_name)[:count]
                who = agent.algo if agent.seed is None else f"{agent.algo}_seed{agent.seed}"
                label = who.replace("_seed", " seed ")
                for film in films:
                    name = Path(tmp) / f"{who}_scenario{film.seed}.mp4"
                    write_video(name, config, [film], f"{label}, {cond.label}", fps)
                    assert target.tracker is not None and target.parent_run_id is not None
                    target.tracker.log_artifact(target.parent_run_id, name, folder)
                    logged.append(f"{folder}/{name.name}")
    return logged
