"""Episode videos: one frame per step, the robot drawn where the episode put it, files that
decode, the very episodes navbench evaluate counts, people and floor plans drawn."""

import imageio.v3 as iio
import numpy as np
import pytest
from typer.testing import CliRunner

from navbench import load_policy
from navbench.agents.baselines.reactive import ReactiveController
from navbench.cli import app
from navbench.envs.features import world_env_config
from navbench.evaluation.episodes import evaluation_seeds, run_episodes
from navbench.evaluation.videos import ROBOT_RGB, FrameDrawer, film_episodes, write_video
from tests.test_examples_deploy import POLICY

ROOM = {"n_obstacles": 150}


@pytest.fixture(scope="module")
def td3():
    return load_policy(POLICY)


def _robot_pixels(frame):
    """Centre (column, row) of the pixels of the robot's colour, or None."""
    close = np.abs(frame.astype(int) - np.array(ROBOT_RGB)).sum(axis=-1) < 60
    rows, cols = np.nonzero(close)
    return None if rows.size == 0 else np.array([cols.mean(), rows.mean()])


def test_films_are_the_episodes_evaluate_counts(td3):
    seeds = evaluation_seeds(6)
    films = film_episodes(td3, seeds, ROOM, "navbench/IndoorNav-v0")
    counted = run_episodes(td3, seeds, ROOM, "navbench/IndoorNav-v0")
    for film, episode in zip(films, counted, strict=True):
        outcome = "success" if episode.success else "collision" if episode.collision else "timeout"
        assert (film.trace.outcome, film.steps) == (outcome, episode.steps)
        driven = np.hypot(*np.diff(film.trace.path, axis=0).T).sum()
        assert driven == pytest.approx(episode.path_length_m)


def test_a_gif_has_the_start_and_a_frame_per_step_with_the_robot_where_the_trace_says(
    td3, tmp_path
):
    (film,) = film_episodes(td3, evaluation_seeds(1), ROOM, "navbench/IndoorNav-v0")
    config = world_env_config("navbench/IndoorNav-v0", ROOM)
    path = write_video(tmp_path / "td3.gif", config, [film], "td3")
    frames = iio.imread(path, index=None)
    assert frames.shape == (film.steps + 1, 640, 640, 3)  # the start had no frame (a walk)
    drawer = FrameDrawer(config, film)
    expected = drawer.to_pixels(film.trace.path)
    seen = np.array([_robot_pixels(f) for f in frames])
    assert np.abs(seen - expected).max() < 2.0  # pixels, every frame
    assert np.abs(np.diff(expected, axis=0)).max() > 2.0  # and the robot does move


def test_an_mp4_decodes_to_the_start_and_one_frame_per_step(td3, tmp_path):
    films = film_episodes(td3, evaluation_seeds(2), ROOM, "navbench/IndoorNav-v0")
    config = world_env_config("navbench/IndoorNav-v0", ROOM)
    path = write_video(tmp_path / "two.mp4", config, films)
    frames = iio.imread(path, plugin="FFMPEG", index=None)
    assert frames.shape == (sum(f.steps + 1 for f in films), 640, 640, 3)
    first = _robot_pixels(frames[0])
    expected = FrameDrawer(config, films[0]).to_pixels(films[0].trace.path[0])[0]  # its start
    assert np.abs(first - expected).max() < 3.0  # H.264 keeps the robot where it was


def test_people_and_the_floor_plan_are_drawn():
    params = {"map": "depot", "n_pedestrians": 3}
    world = "navbench/IndoorNavMap-v0"
    config = world_env_config(world, params)
    (film,) = film_episodes(ReactiveController(config), evaluation_seeds(1), params, world)
    assert film.trace.pedestrians.shape == (film.steps + 1, 3, 2)
    frame = FrameDrawer(config, film, "reactive").frame(0)
    pink = np.abs(frame.astype(int) - np.array([227, 119, 194])).sum(axis=-1) < 40
    black = (frame.max(axis=-1) < 60).sum()  # the depot's walls, occupied cells drawn dark
    assert pink.sum() > 20 and black > 2000


def test_render_refuses_a_bad_file_name_in_one_line(tmp_path):
    out = tmp_path / "episode.avi"
    result = CliRunner().invoke(app, ["render", "--algo", "reactive", "--out", str(out)])
    assert result.exit_code == 2
    assert result.output.strip() == "error: --out: a video is .mp4 or .gif, got episode.avi"
    assert not out.exists()
    folder = tmp_path / "films"  # a walk's: "a video is .mp4 or .gif, got films"
    folder.mkdir()
    result = CliRunner().invoke(app, ["render", "--algo", "reactive", "--out", str(folder)])
    assert result.exit_code == 2
    assert result.output.strip() == f"error: --out: {folder} is a folder; give --out a file name"


def test_evaluate_videos_film_the_evaluations_own_batch(td3):
    """evaluate --videos films the evaluation's whole batch and keeps the first: those are the
    counted episodes exactly (an outside agent's products may round otherwise in another
    batch). A navbench policy's are the same alone: scenario 1000000002 ended a step apart
    filmed in a batch of 3 and of 20 before batches were computed in chunks of one size."""
    seeds = evaluation_seeds(20)
    counted = run_episodes(td3, seeds, ROOM, "navbench/IndoorNav-v0")
    in_batch = film_episodes(td3, seeds, ROOM, "navbench/IndoorNav-v0")[:3]
    alone = film_episodes(td3, seeds[:3], ROOM, "navbench/IndoorNav-v0")
    for batch, single, episode in zip(in_batch, alone, counted[:3], strict=True):
        assert batch.steps == episode.steps
        driven = np.hypot(*np.diff(batch.trace.path, axis=0).T).sum()
        assert driven == pytest.approx(episode.path_length_m, rel=1e-12)
        np.testing.assert_array_equal(single.trace.start, batch.trace.start)  # one scenario
        np.testing.assert_array_equal(single.trace.goal, batch.trace.goal)
        np.testing.assert_array_equal(single.trace.path, batch.trace.path)  # one episode
