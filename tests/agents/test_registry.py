"""The algorithm registry: variants, fixed settings, the Population check, plugin objects."""

import sys
import textwrap

import pytest

from navbench.agents import ALGOS, AlgoSpec, TD3Config
from navbench.agents.registry import ALGOS as SAME_ALGOS
from navbench.agents.registry import variant_label
from navbench.registry import Registry
from navbench.reporting.tables import ReportRow, paper_row
from navbench.training.trainer import PopulationTrainer
from tests.fake_plugins import install_fake_plugin


def test_variants_share_classes_and_differ_in_settings():
    assert ALGOS is SAME_ALGOS
    ddpg, dl_ddpg, td3 = (ALGOS.get(n) for n in ("ddpg", "dl-ddpg", "td3"))
    assert ddpg.config is dl_ddpg.config is td3.config is TD3Config
    assert ddpg.population == td3.population
    assert (ddpg.replay_noise, dl_ddpg.replay_noise, ALGOS.get("oracle").replay_noise) == (
        0.0,
        0.05,
        None,
    )
    assert dl_ddpg.make_config().with_(replay_noise_std=0.0) == ddpg.make_config()
    assert ddpg.make_config(n_critics=1).n_critics == 1  # the fixed value itself is fine
    with pytest.raises(ValueError, match="n_critics: fixed at 1"):
        ddpg.make_config(n_critics=2)


@pytest.mark.parametrize(
    ("algo", "noise", "label"),
    [
        ("td3", 0.0, "td3"),
        ("td3", 0.05, "dl-td3"),
        ("sac", 0.2, "dl-sac-noise0.2"),
        ("dl-ddpg", 0.05, "dl-ddpg"),
        ("dl-ddpg", 0.0, "ddpg"),
        ("redq", 0.05, "dl-redq"),
    ],
)
def test_variant_labels(algo, noise, label):
    assert variant_label(algo, TD3Config(replay_noise_std=noise)) == label


def test_the_papers_row_goes_with_the_variant_at_any_noise():
    def row(variant):
        return ReportRow("run", variant.removeprefix("dl-"), "id", "train", variant)

    assert paper_row(row("dl-ddpg-noise0.131276")) == "DL-DDPG"
    assert paper_row(row("ddpg")) == "DDPG" and paper_row(row("td3")) == "TD3"
    assert paper_row(row("dl-td3")) == "" and paper_row(row("sac")) == ""


class _NotAPopulation:
    def __init__(self, configs, seeds, obs_dim, act_dim):
        self.configs, self.seeds = configs, seeds


def test_a_population_class_that_misses_the_interface_is_refused_by_name():
    ALGOS.register("broken", AlgoSpec("a broken plugin", TD3Config, _NotAPopulation))
    try:
        with pytest.raises(TypeError, match="missing: act, store, ready, learn"):
            PopulationTrainer([TD3Config()], [0], {"n_obstacles": 10}, algo="broken")
    finally:
        ALGOS._entries.pop("broken")


def test_a_plugin_object_that_is_no_algospec_is_skipped_with_a_warning(tmp_path, monkeypatch):
    source = textwrap.dedent(
        '''
        from navbench.agents import AlgoSpec, TD3Config

        PATH = "navbench.agents.td3.population:TD3Population"
        GOOD = AlgoSpec("a good plugin", TD3Config, PATH)

        def not_a_spec():
            """Not an AlgoSpec."""
        '''
    )
    entries = {"good": "fake_algo_plugin:GOOD", "bad": "fake_algo_plugin:not_a_spec"}
    install_fake_plugin(
        tmp_path, monkeypatch, "fake_algo_plugin", source, "navbench.tests.algos", entries
    )
    reg = Registry("algorithm", "navbench.tests.algos", accepts=lambda v: isinstance(v, AlgoSpec))
    with pytest.warns(
        UserWarning, match="skipping algorithm plugin 'bad'.*not a navbench algorithm"
    ):
        names = reg.names()
    assert names == ["good"] and reg.entry("good").description == "a good plugin"
    sys.modules.pop("fake_algo_plugin", None)


def test_an_algorithm_is_named_by_module_and_attribute_as_a_world_is(tmp_path, monkeypatch):
    import yaml
    from typer.testing import CliRunner

    from navbench.cli import app
    from tests.tiny_specs import tiny_spec

    (tmp_path / "my_algos.py").write_text(
        "from navbench.agents import AlgoSpec, TD3Config\n"
        "FAST = AlgoSpec('TD3 from my_algos', TD3Config,\n"
        "                'navbench.agents.td3.population:TD3Population')\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    spec = tiny_spec(4, 0, 1, "by-path")
    spec["algo"]["name"] = "my_algos:FAST"
    spec["train"]["seeds"] = [0]
    (tmp_path / "spec.yaml").write_text(yaml.safe_dump(spec))
    runs = tmp_path / "runs"
    try:
        result = CliRunner().invoke(app, ["train", str(tmp_path / "spec.yaml"), "--out", str(runs)])
        assert result.exit_code == 0, result.output
        assert ALGOS.get("my_algos:FAST").description == "TD3 from my_algos"
        evaluate = ["evaluate", "latest", "--episodes", "2", "--obstacles", "0"]
        result = CliRunner().invoke(app, [*evaluate, "--runs", str(runs)])
        assert result.exit_code == 0, result.output
        assert "FAST" in result.output
        bad = CliRunner().invoke(app, ["train", "--algo", "no_such_module:X", "--out", str(runs)])
        assert bad.exit_code == 2
        assert "cannot import no_such_module" in bad.output and len(bad.output.splitlines()) == 1
    finally:
        ALGOS._entries.pop("my_algos:FAST", None)
        sys.modules.pop("my_algos", None)
