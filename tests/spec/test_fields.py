"""The spec's fields as rows to read (``navbench spec schema --fields``), made from the
sections' declarations and each algorithm's config."""

import dataclasses

from navbench.envs.config import IndoorNavConfig
from navbench.spec.fields import FieldRow, algo_fields, spec_fields, type_name


def test_every_section_and_field_is_a_row_with_its_type_default_and_meaning():
    sections = spec_fields()
    assert list(sections) == ["env", "algo", "train", "eval", "tracking"]
    env = {row.key: row for row in sections["env"]}
    declared = {f.name for f in dataclasses.fields(IndoorNavConfig)} - {"reward"}
    assert declared <= set(env) and "reward.collision" in env
    assert env["max_speed"] == FieldRow("max_speed", "float > 0", "2.0", "top speed (m/s)")
    assert (
        env["n_obstacles"].type == "int | [int, int]" and env["n_obstacles"].default == "[100, 200]"
    )
    assert (
        env["max_turn"].default == "0.785398" and env["action_fault_prob"].type == "float in [0, 1]"
    )
    assert env["action_fault"].type == "none | delay | runaway"
    train = {row.key: row for row in sections["train"]}
    assert train["seeds"].type == "list[int], not empty" and train["threads"].default == "null"
    algo = {row.key: row for row in sections["algo"]}
    assert algo["name"].default == '"dl-ddpg"' and algo["noise_std"].default == "0.05"
    assert algo["gamma"] == FieldRow("gamma", "float in [0, 1]", "0.99", "discount factor")
    assert [row.key for row in sections["algo"]].count("noise_std") == 1


def test_each_algorithm_has_its_own_rows_and_a_baseline_none():
    sac = {row.key for row in algo_fields("sac")}
    assert {"alpha_lr", "target_entropy", "noise_std"} <= sac and "policy_delay" not in sac
    ddpg = {row.key: row for row in algo_fields("ddpg")}
    assert ddpg["n_critics"].default == "1" and "fixed by ddpg" in ddpg["n_critics"].meaning
    assert algo_fields("reactive") == []
    assert {row.key for row in spec_fields("td3")["algo"]} >= {"name", "preset", "policy_delay"}


def test_type_names_read_as_a_spec_file_writes_them():
    from pathlib import Path
    from typing import Literal

    assert type_name(tuple[int, ...]) == "list[int]" and type_name(Path) == "path"
    assert type_name(float | None) == "float | null" and type_name(Literal[1, 2]) == "1 | 2"
