"""Every learner through the CLI: SAC and TD3 with replay noise train, evaluate and report under
names that tell them apart; per-algorithm spec sections and their errors."""

import json
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from navbench.cli import app
from navbench.spec import load_spec
from navbench.tracking import Tracker
from tests.conftest import invoke_ok
from tests.tiny_specs import tiny_spec

runner = CliRunner()


def test_sac_and_td3_with_replay_noise_train_evaluate_and_report(tmp_path):
    spec = tmp_path / "tiny.yaml"
    spec.write_text(yaml.safe_dump(tiny_spec(8, 4, 4, "algos")))
    out = tmp_path / "runs"
    invoke_ok("train", spec, "--algo", "sac", "--out", out, "-q")
    invoke_ok("train", spec, "--algo", "td3", "--noise-std", "0.05", "--out", out, "-q")
    # a run name may hold the variant: the paper preset's runs are "{variant}-preset-train"
    named = ["--set", "tracking.run_name={variant}-tiny", "--episodes", "2", "--seeds", "0"]
    invoke_ok("train", spec, "--algo", "ddpg", "--noise-std", "0.1", *named, "--out", out, "-q")
    rays = ["--set", "algo.noise_target=rays", "--set", "algo.noise_clipped=true"]
    invoke_ok("train", spec, "--algo", "ddpg", "--noise-std", "0.1", *rays, *named, "--out", out)
    for name in ("sac-train", "dl-td3-train"):
        invoke_ok(
            "evaluate", f"latest:{name}", "--episodes", "6", "--obstacles", "0,5", "--runs", out
        )
    tracker = Tracker.connect(None, out, create=False)
    (experiment,) = [e for e in tracker.client.search_experiments() if e.name == "algos"]
    runs = tracker.client.search_runs([experiment.experiment_id], "tags.`navbench.kind` = 'train'")
    tags = {r.info.run_name: r.data.tags for r in runs}
    assert tags["dl-td3-train"]["algo"] == "td3"
    assert tags["dl-td3-train"]["navbench.variant"] == "dl-td3"
    assert tags["dl-td3-train"]["replay_noise_std"] == "0.05"
    assert tags["sac-train"]["navbench.variant"] == "sac"
    assert tags["dl-ddpg-noise0.1-tiny"]["replay_noise_std"] == "0.1"
    assert "replay_noise_kind" not in tags["dl-ddpg-noise0.1-tiny"]  # every component
    assert tags["dl-ddpg-noise0.1-rays-clipped-tiny"]["replay_noise_kind"] == "rays-clipped"
    report = tmp_path / "report"
    invoke_ok("report", "--experiment", "algos", "--out", report, "--runs", out)
    text = (report / "report.md").read_text()
    assert "| sac-train |" in text and "| dl-td3-train |" in text
    assert "(td3 as dl-td3)" in text and "(sac)" in text
    assert (report / "trajectory_5.png").exists()  # drawn with SAC's or TD3's policy


def test_list_algos_shows_each_registrations_description_and_replay_noise():
    output = runner.invoke(app, ["list", "algos"]).output
    lines = {line.split()[1]: line for line in output.splitlines() if line.startswith("│ ")}
    assert "SAC: squashed Gaussian actor" in lines["sac"] and "0.05" in lines["dl-sac"]
    assert "0.05" in lines["dl-td3"] and "0.05" in lines["dl-ddpg"]
    assert " 0 " in lines["td3"] and " - " in lines["reactive"]


def test_the_schema_accepts_every_example_spec_and_refuses_what_the_loader_refuses():
    import jsonschema

    schema = json.loads(invoke_ok("spec", "schema"))
    examples = Path(__file__).resolve().parents[2] / "examples"
    files = [
        *examples.glob("*.yaml"),
        *examples.glob("paper/*.yaml"),
        examples / "paper/sweep/best.yaml",
    ]
    loaded = [yaml.safe_load(f.read_text()) for f in files]
    specs = [s for s in loaded if "space" not in s and "grid" not in s]  # not sweep files
    specs.append({"algo": {"name": "sac", "alpha_lr": None, "noise_std": 0.1}})  # null = preset
    specs.append({"algo": {"actor_lr": 0.001}})  # no name: the default algorithm
    for spec in specs:
        jsonschema.validate(spec, schema)
    for bad in (
        {"algo": {"name": "sac", "policy_delay": 2}},
        {"algo": {"name": "td3", "actr_lr": 0.1}},
        {"algo": {"name": "ddpg", "n_critics": 2}},
        {"trian": {"episodes": 3}},
    ):
        with pytest.raises(jsonschema.ValidationError):
            jsonschema.validate(bad, schema)


def test_spec_schema_lists_each_algorithms_own_fields(tmp_path):
    schema = json.loads(invoke_ok("spec", "schema"))
    choices = {c["title"]: c for c in schema["$defs"]["AlgoSection"]["oneOf"]}
    assert {"td3", "dl-td3", "ddpg", "dl-ddpg", "sac", "dl-sac", "oracle", "reactive"} <= set(
        choices
    )
    sac = choices["sac"]["properties"]
    assert {"alpha_lr", "initial_alpha", "target_entropy", "noise_std"} <= set(sac)
    assert "policy_delay" not in sac
    fixed = choices["ddpg"]["properties"]["n_critics"]  # DDPG's single critic
    assert fixed["anyOf"] == [{"const": 1}, {"type": "null"}]
    assert choices["dl-sac"]["properties"]["noise_std"]["default"] == 0.05
    assert choices["dl-ddpg"]["properties"]["actor_lr"]["description"]
    assert set(choices["reactive"]["properties"]) == {"name", "preset"}


@pytest.mark.parametrize(
    ("args", "needles"),
    [
        (
            ["--algo", "sac", "--set", "algo.policy_delay=2"],
            ["algo.policy_delay", "unknown key for sac"],
        ),
        (["--algo", "td3", "--set", "algo.alpha_lr=0.1"], ["algo.alpha_lr", "unknown key for td3"]),
        (["--algo", "ddpg", "--set", "algo.n_critics=2"], ["algo.n_critics", "fixed at 1", "ddpg"]),
        (
            ["--algo", "sac", "--set", "algo.alpha_lr=-1"],
            ["algo.alpha_lr", "greater than 0", "sac"],
        ),
        (["--algo", "reactive", "--noise-std", "0.1"], ["algo", "baseline"]),
        (
            ["--noise-std", "0.1", "--set", "algo.replay_noise_std=0.2"],
            ["algo.noise_std", "set replay noise once"],
        ),
        (
            ["--algo", "td3", "--set", "algo.noise_target=ray"],
            ["algo.noise_target", "must be all, rays or a list of observation indices", "td3"],
        ),
        (["--algo", "oracle", "--set", "algo.noise_clipped=true"], ["algo", "baseline"]),
    ],
)
def test_a_bad_hyperparameter_names_the_field_and_the_algorithm(tmp_path, args, needles):
    out = tmp_path / "runs"
    result = runner.invoke(app, ["train", *args, "--out", str(out)])
    assert result.exit_code == 2, result.output
    assert len(result.output.strip().splitlines()) == 1
    for needle in needles:
        assert needle in result.output
    assert not out.exists()


def test_replay_noise_reaches_every_off_policy_learner_and_names_the_run():
    for algo, noise, variant in [
        ("td3", 0.05, "dl-td3"),
        ("sac", 0.05, "dl-sac"),
        ("ddpg", 0.1, "dl-ddpg-noise0.1"),
        ("dl-ddpg", None, "dl-ddpg"),
        ("dl-ddpg", 0.0, "ddpg"),
        ("dl-td3", None, "dl-td3"),
        ("sac", None, "sac"),
    ]:
        spec = load_spec(shortcuts={"algo.name": algo, "algo.noise_std": noise})
        expected = 0.05 if noise is None and algo.startswith("dl-") else (noise or 0.0)
        assert spec.algo.agent_config().replay_noise_std == expected, algo
        assert spec.algo.variant() == variant, (algo, noise)


def test_old_spec_files_with_null_hyperparameters_still_load():
    # what navbench 0.1 wrote as spec.yaml into every training run
    old = Path(__file__).resolve().parents[2] / "examples" / "paper" / "sweep" / "best.yaml"
    data = yaml.safe_load(old.read_text()) if old.exists() else None
    text = {
        "algo": {
            "name": "dl-ddpg",
            "preset": "paper",
            "noise_std": None,
            "actor_lr": None,
            "policy_noise": None,
            "hidden": None,
            "updates_per_step": 2,
        },
    }
    from navbench.spec import build_spec

    spec = build_spec(text)
    assert spec.algo.agent_config().updates_per_step == 2
    assert spec.algo.agent_config().replay_noise_std == 0.05
    if data is not None:
        assert build_spec(data).algo.name == data["algo"]["name"]
