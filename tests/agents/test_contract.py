"""check_population: a learner that would fail only at trainer.policy(), at a resume or in its
agents' independence is refused before a training starts, in one line."""

import dataclasses

import pytest
import torch
import yaml

from navbench.agents import ALGOS
from navbench.agents.contract import PopulationContractError, check_population
from navbench.agents.td3.population import TD3Population
from tests.tiny_specs import tiny_spec


class TransposedTD3(TD3Population):
    """Hands out nn.Linear's (out, in) layout instead of navbench's (in, out)."""

    def actor_weights(self, agent):
        weights = super().actor_weights(agent)
        return [w.T.contiguous() if w.ndim == 2 else w for w in weights]


class SquareTransposedTD3(TD3Population):
    """Transposes only its square matrices, so every shape is right."""

    def actor_weights(self, agent):
        weights = super().actor_weights(agent)
        return [
            w.T.contiguous() if w.ndim == 2 and w.shape[0] == w.shape[1] else w for w in weights
        ]


class SharedNoiseTD3(TD3Population):
    """Explores with one generator for all agents: agent 1 depends on agent 0."""

    shared = torch.Generator().manual_seed(5)

    def act(self, obs, explore):
        actions = super().act(obs, explore)
        if explore:
            actions = actions + 0.01 * torch.rand(actions.shape, generator=self.shared)
        return actions.clamp(-1, 1)


class ForgetfulTD3(TD3Population):
    """Restores everything but the exploration streams."""

    def load_state_dict(self, state):
        state = {k: v for k, v in state.items() if k != "generators"}
        super().load_state_dict({**self.state_dict(), **state})


@pytest.fixture
def registered():
    names = []

    def register(name, population):
        spec = dataclasses.replace(ALGOS.get("td3"), population=population)
        ALGOS.register(name, spec, f"td3 with a fault: {population.__doc__}")
        names.append(name)
        return name

    yield register
    for name in names:
        ALGOS._entries.pop(name)


def _config(hidden=(8, 8)):
    return ALGOS.get("td3").make_config(hidden=hidden, learning_starts=0, batch_size=4)


def test_the_built_in_learners_meet_the_contract():
    for name in ("td3", "ddpg", "dl-ddpg", "sac", "dl-sac"):
        check_population(name, ALGOS.get(name).make_config(hidden=(8, 8), learning_starts=0), 16, 2)


@pytest.mark.parametrize(
    ("population", "hidden", "message"),
    [
        (TransposedTD3, (8, 8), r"shapes \[\(8, 16\), \(8, 8\), \(2, 8\)\].*W as \(in, out\)"),
        (SquareTransposedTD3, (16, 16), "do not give the population's deterministic actions"),
        (SharedNoiseTD3, (8, 8), "agent 1 acts differently from a lone agent"),
        (ForgetfulTD3, (8, 8), "restored from its state_dict.. acts differently"),
    ],
)
def test_a_faulty_population_is_named(registered, population, hidden, message):
    name = registered(f"tests-{population.__name__.lower()}", population)
    with pytest.raises(PopulationContractError, match=message):
        check_population(name, _config(hidden), 16, 2)


def test_navbench_train_refuses_the_transposed_plugin_in_one_line(tmp_path):
    """A plugin module of its own (named module:attr, in a navbench process of its own) whose
    actor_weights use nn.Linear's layout: refused before any run is made."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    (tmp_path / "transposed_plugin.py").write_text(
        "import dataclasses\n"
        "from navbench.agents import ALGOS\n"
        "from navbench.agents.td3.population import TD3Population\n\n"
        "class Transposed(TD3Population):\n"
        "    def actor_weights(self, agent):\n"
        "        return [w.T.contiguous() if w.ndim == 2 else w\n"
        "                for w in super().actor_weights(agent)]\n\n"
        "TRANSPOSED = dataclasses.replace(ALGOS.get('td3'), population=Transposed,\n"
        "                                 description='td3 in nn.Linear layout')\n"
    )
    spec = tiny_spec(4, 0, 1, "contract")
    spec["algo"]["name"] = "transposed_plugin:TRANSPOSED"
    (tmp_path / "spec.yaml").write_text(yaml.safe_dump(spec))
    paths = [str(tmp_path), *filter(None, [os.environ.get("PYTHONPATH")])]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(paths)}
    env.pop("MLFLOW_TRACKING_URI", None)
    navbench = Path(sys.executable).with_name("navbench")
    command = [str(navbench), "train", "spec.yaml", "--runs", "runs"]
    result = subprocess.run(command, cwd=tmp_path, env=env, capture_output=True, text=True)
    assert result.returncode == 2, result.stdout + result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "population does not meet navbench's population contract" in lines[0]
    assert "W as (in, out)" in lines[0] and result.stdout == ""
    assert not (tmp_path / "runs").exists()  # no half-made run: not even the store
