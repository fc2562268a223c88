"""navbench's worlds in gymnasium's registry: the three idioms users have, each in a fresh
interpreter (a registration left over from another test must not make them pass)."""

import json
import subprocess
import sys

import pytest


def _fresh(code: str) -> str:
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    return out.stdout.strip()


@pytest.mark.parametrize(
    "code",
    [
        # gymnasium's own idiom, navbench imported first or second
        "import navbench, gymnasium as gym; gym.register_envs(navbench)",
        "import gymnasium as gym, navbench; gym.register_envs(navbench)",
        # gymnasium imports the module named before the colon
        "import gymnasium as gym; gym.make('navbench:navbench/IndoorNav-v0')",
        # rl-baselines3-zoo's --gym-packages navbench: an import of the package by name
        "import importlib, gymnasium as gym; importlib.import_module('navbench')",
    ],
)
def test_import_navbench_registers_its_worlds(code):
    check = (
        "; env = gym.make('navbench/IndoorNav-v0'); obs, _ = env.reset(seed=0)"
        "; vec = gym.make_vec('navbench/IndoorNavDynamic-v0', num_envs=3, "
        "vectorization_mode='vector_entry_point')"
        "; print(obs.shape[0], vec.num_envs, type(vec).__name__)"
    )
    assert _fresh(code + check) == "16 3 DynamicNavVectorEnv"


def test_import_navbench_alone_does_not_import_gymnasium():
    code = "import sys, navbench; print(json.dumps('gymnasium' in sys.modules))"
    assert json.loads(_fresh("import json; " + code)) is False


def test_an_outside_registration_is_trainable_by_module_and_id(tmp_path):
    (tmp_path / "corridor_world.py").write_text(
        "import gymnasium as gym\n"
        "from navbench.envs import IndoorNavVectorEnv\n"
        "class CorridorVectorEnv(IndoorNavVectorEnv):\n"
        "    '''A long corridor with a few cylinders.'''\n"
        "    def __init__(self, num_envs=1, **params):\n"
        "        params = {'arena_size': (30.0, 9.0), 'n_obstacles': 5,\n"
        "                  'min_start_goal_distance': 15.0, **params}\n"
        "        super().__init__(num_envs=num_envs, **params)\n"
        "gym.register(id='corridor/Corridor-v0', vector_entry_point=CorridorVectorEnv)\n"
    )
    code = (
        "import sys; sys.path.insert(0, sys.argv[1]); "
        "from navbench.spec import load_spec; from navbench.training.run import check_trainable; "
        "from navbench.envs import ENVS; "
        "name = 'env.name=corridor_world:corridor/Corridor-v0'; "
        "spec = load_spec(sets=[name, 'env.max_steps=40']); "
        "check_trainable(spec); print(spec.env.name, sorted(spec.env.params()), "
        "'corridor/Corridor-v0' in ENVS.names())"
    )
    out = subprocess.run(
        [sys.executable, "-c", code, str(tmp_path)], capture_output=True, text=True
    )
    assert out.returncode == 0, out.stderr
    # the outside world gets only the keys the spec sets; its own defaults stand
    assert out.stdout.split() == ["corridor_world:corridor/Corridor-v0", "['max_steps']", "True"]


def test_an_env_that_misses_the_contract_is_refused_by_name():
    import gymnasium as gym

    from navbench.envs import IndoorNavVectorEnv
    from navbench.envs.contract import EnvContractError, check_env_contract

    class NoClearance(IndoorNavVectorEnv):
        def step(self, actions):
            obs, reward, terminated, truncated, info = super().step(actions)
            info.pop("clearance")
            return obs, reward, terminated, truncated, info

    gym.register(id="tests/NoClearance-v0", vector_entry_point=NoClearance)
    try:
        with pytest.raises(EnvContractError, match=r"missing: info\['clearance'\]"):
            check_env_contract("tests/NoClearance-v0", {"n_obstacles": 5})
    finally:
        del gym.registry["tests/NoClearance-v0"]
    with pytest.raises(EnvContractError, match="CartPole-v1 cannot be built as a navbench"):
        check_env_contract("CartPole-v1")


def test_a_world_is_held_to_what_its_features_declare():
    """A declared condition keyword the world refuses, or a static map with no obstacles to
    plan on, is named before anything trains."""
    import gymnasium as gym

    from navbench.envs import IndoorNavVectorEnv
    from navbench.envs.contract import EnvContractError, check_env_contract
    from navbench.envs.features import CONDITION_KEYWORDS, WorldFeatures, world_features

    class Deaf(IndoorNavVectorEnv):
        """Says it takes sensor noise; refuses it."""

        features = WorldFeatures(static_map=True, conditions=CONDITION_KEYWORDS)

        def __init__(self, num_envs=1, sensor_noise_std=0.0, **params):
            if sensor_noise_std:
                raise TypeError("no sensor noise here")
            super().__init__(num_envs=num_envs, **params)

    class Undeclared(IndoorNavVectorEnv):
        """Declares nothing of its own: a base's declaration is not inherited."""

    gym.register(id="tests/Deaf-v0", vector_entry_point=Deaf)
    gym.register(id="tests/Undeclared-v0", vector_entry_point=Undeclared)
    try:
        refused = r"condition sensor_noise_std \(declared; TypeError"
        with pytest.raises(EnvContractError, match=refused):
            check_env_contract("tests/Deaf-v0", {"n_obstacles": 5})
        assert world_features("tests/Deaf-v0").static_map
        assert not world_features("tests/Undeclared-v0").static_map
        assert world_features("navbench/IndoorNav-v0").static_map
        assert not world_features("navbench/IndoorNavDynamic-v0").static_map
    finally:
        del gym.registry["tests/Deaf-v0"], gym.registry["tests/Undeclared-v0"]
