"""IndoorNavMap-v0: IndoorNav's robot on real floor plans. Rays and collisions against the map's
cells, the same observation layout at a map-independent scale, seeding, several maps,
pedestrians in free space, the oracle's plans, and bad maps in one line."""

import math
import re

import gymnasium as gym
import numpy as np
import pytest
import yaml
from PIL import Image

import navbench  # noqa: F401 (registers the worlds)
from navbench.agents.baselines.oracle import OracleController
from navbench.envs import make
from navbench.envs.mapworld.config import MapNavConfig
from navbench.envs.mapworld.occupancy import MapError
from navbench.envs.rollout import run_episodes

MAP_ID = "navbench/IndoorNavMap-v0"


def _corridor_map(folder, name="corridor"):
    """A 10 x 3 m room at 0.1 m (walls one cell thick) split by a wall at x = 5 m with a 1 m
    door at y in [1, 2] m."""
    free = np.zeros((30, 100), dtype=bool)
    free[1:-1, 1:-1] = True
    free[:, 50] = False
    free[10:20, 50] = True
    Image.fromarray(np.where(np.flipud(free), 254, 0).astype(np.uint8)).save(folder / f"{name}.png")
    data = {"image": f"{name}.png", "resolution": 0.1, "origin": [0.0, 0.0, 0.0], "negate": 0}
    path = folder / f"{name}.yaml"
    path.write_text(yaml.safe_dump({**data, "occupied_thresh": 0.65, "free_thresh": 0.196}))
    return path


def test_the_observation_is_indoornavs_layout_with_map_independent_scales():
    env = gym.make(MAP_ID, map="willow")
    obs, info = env.reset(seed=4)
    assert obs.shape == (16,) and env.observation_space.contains(obs)
    core = env.unwrapped._core
    distance = math.dist(core.position[0], core.goal[0])
    assert obs[12] == pytest.approx(min(distance / 50.0, 1.0), abs=1e-6)
    depot = make(MAP_ID, map="depot").config
    assert depot.goal_scale == env.unwrapped.config.goal_scale == 50.0
    assert info["map_index"] == 0


def test_the_rays_are_the_maps_exact_ranges_from_the_robots_pose():
    env = make(MAP_ID, num_envs=64, map="willow")
    obs, _ = env.reset(seed=11)
    core, room = env.core, env.core.rooms[0]
    for _ in range(5):
        obs, *_ = env.step(np.random.default_rng(0).uniform(-1, 1, (64, 2)))
    angles = core.heading[:, None] + core.ray_angles[None, :]
    x = np.repeat(core.position[:, :1], 12, axis=1)
    y = np.repeat(core.position[:, 1:], 12, axis=1)
    expected = room.obstacles.cast_rays(x, y, np.cos(angles), np.sin(angles), 5.0)
    np.testing.assert_allclose(obs[:, :12], expected / 5.0, rtol=0, atol=1e-6)


def test_driving_into_the_wall_of_a_corridor_stops_at_contact(tmp_path):
    env = gym.make(MAP_ID, map=str(_corridor_map(tmp_path)), min_start_goal_distance=1.0)
    # facing the dividing wall (x = 5.0 m) at y = 0.5 m, below the door
    env.reset(seed=0, options={"start": [4.0, 0.5], "goal": [8.0, 1.5], "heading": 0.0})
    for _ in range(20):
        *_, terminated, _, info = env.step(np.array([1.0, 0.0]))
        if terminated:
            break
    assert info["collision"] and not info["is_success"]
    assert info["position"][0] == pytest.approx(5.0 - 0.25, abs=1e-9)
    assert info["clearance"] == pytest.approx(0.0, abs=1e-9)


def test_the_robot_passes_the_door_and_reaches_the_goal(tmp_path):
    env = gym.make(MAP_ID, map=str(_corridor_map(tmp_path)), min_start_goal_distance=1.0)
    env.reset(seed=0, options={"start": [3.0, 1.5], "goal": [8.0, 1.5], "heading": 0.0})
    for _ in range(60):
        *_, terminated, truncated, info = env.step(np.array([1.0, 0.0]))
        if terminated or truncated:
            break
    assert info["is_success"]


def test_a_vector_env_seeded_s_is_the_single_env_seeded_s_plus_i():
    vec = make(MAP_ID, num_envs=3, map=["depot", "willow"])
    actions = np.random.default_rng(5).uniform(-1, 1, (30, 3, 2))
    obs, _ = vec.reset(seed=20)
    seen = [obs]
    for a in actions:
        obs, *_ = vec.step(a)
        seen.append(obs)
    for i in range(3):
        single = gym.make(MAP_ID, map=["depot", "willow"])
        obs, _ = single.reset(seed=20 + i)
        done = False
        for step, a in enumerate(actions):
            np.testing.assert_array_equal(obs, seen[step][i])
            if done:
                break
            obs, _, terminated, truncated, _ = single.step(a[i])
            done = terminated or truncated


def test_several_maps_are_drawn_per_episode_from_the_seed():
    vec = make(MAP_ID, num_envs=40, map=["depot", "willow"])
    _, info = vec.reset(seed=0)
    again = make(MAP_ID, num_envs=40, map=["depot", "willow"])
    _, same = again.reset(seed=0)
    np.testing.assert_array_equal(info["map_index"], same["map_index"])
    assert set(info["map_index"].tolist()) == {0, 1}
    depot_width = MapNavConfig(map="depot").arena_size[0]
    on_depot = info["position"][info["map_index"] == 0]
    assert (on_depot[:, 0] <= depot_width).all()


def test_state_dict_continues_exactly():
    a = make(MAP_ID, num_envs=4, map=["depot", "willow"], sensor_noise_std=0.1)
    a.reset(seed=3)
    rng = np.random.default_rng(1)
    for _ in range(10):
        a.step(rng.uniform(-1, 1, (4, 2)))
    b = make(MAP_ID, num_envs=4, map=["depot", "willow"], sensor_noise_std=0.1)
    b.load_state_dict(a.state_dict())
    for _ in range(10):
        action = rng.uniform(-1, 1, (4, 2))
        np.testing.assert_array_equal(a.step(action)[0], b.step(action)[0])


def test_pedestrians_walk_the_maps_free_space():
    env = make(MAP_ID, num_envs=4, map="willow", n_pedestrians=6)
    _, info = env.reset(seed=2)
    room = env.core.rooms[0]
    for _ in range(60):
        _, _, _, _, info = env.step(np.zeros((4, 2)))
        walkers = info["pedestrians"].reshape(-1, 2)
        clear = room.obstacles.clearance(walkers[:, 0], walkers[:, 1], 1.0)
        assert (clear >= 0.3 - 1e-9).all()


def test_the_oracle_plans_through_the_door_and_scores_spl_on_a_map(tmp_path):
    path = str(_corridor_map(tmp_path))
    params = {"map": path, "min_start_goal_distance": 1.0}
    config = MapNavConfig(**params)
    vec = make(MAP_ID, num_envs=1, autoreset_mode="Disabled", **params)
    vec.reset(options={"start": [3.0, 0.6], "goal": [8.0, 0.6], "heading": 0.0})
    oracle = OracleController(config)
    oracle.begin(vec.core)
    through_door = oracle.waypoints[0][: oracle.count[0]]
    assert ((through_door[:, 1] > 1.0) & (np.abs(through_door[:, 0] - 5.0) < 1.0)).any()
    results = run_episodes(OracleController(config), [1, 2, 3, 4], params, MAP_ID)
    assert all(r.row()["success"] for r in results)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"map": "no/such/map.yaml"}, "no/such/map.yaml: no such map file"),
        ({"n_obstacles": 10}, "n_obstacles: the map world has no cylinders"),
        ({"arena_size": (60.0, 60.0)}, "arena_size: is the map's"),
        ({"robot_radius": 5.0}, "no free space where a robot of radius 5 m"),
        ({"min_start_goal_distance": 500.0}, "min_start_goal_distance"),
    ],
)
def test_bad_maps_and_parameters_are_one_line_naming_them(change, message):
    with pytest.raises(ValueError, match=None) as caught:
        env = make(MAP_ID, num_envs=1, **{"map": "depot", **change})
        env.reset(seed=0)
    assert message in str(caught.value) and "\n" not in str(caught.value)


def test_an_unreadable_image_names_the_file(tmp_path):
    (tmp_path / "m.yaml").write_text(
        "image: gone.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\n"
    )
    with pytest.raises(MapError, match=r"gone\.pgm"):
        make(MAP_ID, num_envs=1, map=str(tmp_path / "m.yaml"))


def test_a_delivery_round_runs_between_the_stations_of_its_file(tmp_path):
    stations = tmp_path / "stations.yaml"
    stations.write_text(
        yaml.safe_dump(
            [
                {"name": "dock", "x": 2.0, "y": 3.0},
                {"name": "shelf", "x": 20.0, "y": 9.0},
                {"name": "office", "x": 12.0, "y": 12.0},
            ]
        )
    )
    env = make(MAP_ID, num_envs=30, map="depot", stations=str(stations))
    env.reset(seed=0)
    stops = {(2.0, 3.0), (20.0, 9.0), (12.0, 12.0)}
    pairs = {(tuple(s), tuple(g)) for s, g in zip(env.core.start, env.core.goal, strict=True)}
    assert all(s in stops and g in stops and s != g for s, g in pairs)
    assert len(pairs) > 3  # different rounds from different seeds
    with pytest.raises(ValueError, match="stations: a stations file belongs to one map"):
        make(MAP_ID, map=["depot", "willow"], stations=str(stations))


@pytest.mark.parametrize(
    ("params", "message"),
    [
        # the packaged arena with the map world's defaults: too small once clearance is kept
        (
            {},
            r"\(where the robot fits, 0\.45 m from walls: env\.robot_radius \+ "
            r"env\.spawn_clearance, it spans 1\.96 m\); use a smaller",
        ),
        # wide enough in a straight line, yet no two places that far apart fit the robot
        (
            {"spawn_clearance": 0.0, "min_start_goal_distance": 6.4},
            r"256 draws found no start and goal 6\.4 m apart where the robot fits \(0\.25 m from",
        ),
    ],
)
def test_a_room_too_small_for_its_episodes_is_one_map_line_naming_every_fix(params, message):
    from navbench.envs.contract import check_env_contract

    with pytest.raises(MapError, match=message) as caught:
        check_env_contract(MAP_ID, {"map": "tb3-sandbox", **params})
    fixes = "env.min_start_goal_distance, env.spawn_clearance or env.robot_radius"
    assert fixes in str(caught.value) and "contract" not in str(caught.value)


def test_a_start_or_goal_given_in_a_wall_or_off_the_map_is_refused(tmp_path):
    """The start was checked, the goal was not: an episode ran towards a goal in a wall (or
    outside the map) that it could never reach."""
    env = make(MAP_ID, num_envs=1, map=str(_corridor_map(tmp_path)), min_start_goal_distance=1.0)
    env.reset(seed=0, options={"start": [2.0, 1.5], "goal": [8.0, 1.5]})  # either side of the door
    for key, point, message in (
        ("start", [5.05, 0.5], "options.start: the robot"),
        ("goal", [5.05, 0.5], "options.goal: [5.05, 0.5] lies in a blocked cell"),
        ("goal", [20.0, 1.5], "or outside the map"),
    ):
        other = {"goal": [8.0, 1.5]} if key == "start" else {"start": [2.0, 1.5]}
        with pytest.raises(ValueError, match=re.escape(message)):
            env.reset(seed=0, options={key: point, **other})
