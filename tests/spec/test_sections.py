"""The spec's env: section is made from the environment's own parameter declarations."""

import dataclasses

import pytest
from pydantic import ValidationError, create_model

from navbench.envs.config import IndoorNavConfig, RewardConfig, param
from navbench.spec import EnvSection, RewardSection, load_spec
from navbench.spec.sections import Section, config_fields


def test_every_env_parameter_is_declared_once_and_the_section_follows():
    section = EnvSection.model_fields
    for f in dataclasses.fields(IndoorNavConfig):
        assert f.name in section, f.name
        assert section[f.name].description == f.metadata["description"]
        if f.name not in ("n_obstacles", "reward"):  # training draws 100-200 obstacles
            assert section[f.name].default == f.default
    assert set(section) == {"name", *(f.name for f in dataclasses.fields(IndoorNavConfig))}
    assert set(RewardSection.model_fields) == {f.name for f in dataclasses.fields(RewardConfig)}
    assert section["n_obstacles"].default == (100, 200)


def test_a_declared_bound_reaches_the_section_and_its_error():
    @dataclasses.dataclass(frozen=True)
    class Room:
        width: float = param(4.0, "room width (m)", gt=0)
        doors: int = param(1, "doors", ge=0, le=3)

    Section_ = create_model("RoomSection", __base__=Section, **config_fields(Room, {"doors": 2}))
    assert Section_().doors == 2 and Section_.model_fields["width"].description == "room width (m)"
    with pytest.raises(ValidationError, match="greater than 0"):
        Section_(width=0)
    with pytest.raises(ValidationError, match="less than or equal to 3"):
        Section_(doors=4)


def test_a_bad_env_value_is_named_by_its_field():
    with pytest.raises(Exception, match=r"env\.max_speed"):
        load_spec(sets=["env.max_speed=-1"])


def test_with_tracking_replaces_those_fields_and_keeps_the_rest():
    from pathlib import Path

    from navbench.spec import RunSpec

    spec = RunSpec().with_tracking(experiment="first")
    moved = spec.with_tracking(out=Path("elsewhere"), tracking_uri=None)
    assert moved.tracking.out == Path("elsewhere") and moved.tracking.tracking_uri is None
    assert moved.tracking.experiment == "first" and moved.train == spec.train
    assert spec.tracking.out != Path("elsewhere")  # the spec it came from is unchanged
