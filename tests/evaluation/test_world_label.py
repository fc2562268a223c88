from dataclasses import asdict

from navbench.envs.config import IndoorNavConfig
from navbench.evaluation.world_label import read_world_label, world_label


def test_the_default_world_is_its_env_id_whatever_the_conditions():
    conditions = {"n_obstacles": 40, "action_fault": "delay", "sensor_noise_std": 0.1}
    assert world_label("IndoorNav-v0", conditions) == "navbench/IndoorNav-v0"


def test_parameters_off_the_defaults_are_named_in_key_order():
    params = {"max_steps": 60, "arena_size": [24.0, 24.0], "dt": 0.25, "n_obstacles": 10}
    label = world_label("navbench/IndoorNav-v0", params)
    assert label == "navbench/IndoorNav-v0 arena_size=24x24 dt=0.25 max_steps=60"


def test_a_nested_section_equal_to_its_default_is_the_default_world():
    reward = asdict(IndoorNavConfig().reward)
    assert world_label("navbench/IndoorNav-v0", {"reward": reward}) == "navbench/IndoorNav-v0"
    reward["time"] = 0.1
    assert "reward=" in world_label("navbench/IndoorNav-v0", {"reward": reward})


def test_a_parameter_left_to_the_world_is_not_named_and_old_labels_read_alike():
    # seen in a walk: every map-world run's world read `arena_size=None` (the spec's None
    # against the config's size computed from the map)
    params = {"map": "depot", "arena_size": None, "n_pedestrians": 4}
    label = world_label("navbench/IndoorNavMap-v0", params)
    assert label == "navbench/IndoorNavMap-v0 n_pedestrians=4"
    old = "navbench/IndoorNavMap-v0 arena_size=None n_pedestrians=4"  # tagged by 0.3.0
    assert read_world_label(old) == label and read_world_label(label) == label
    nested = "navbench/IndoorNav-v0 reward=a=1,b=None"  # a value's own None is kept
    assert read_world_label(nested) == nested
