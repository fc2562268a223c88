"""The registry, including plugins declared through entry points."""

import sys
import textwrap

import pytest

from navbench.registry import Registry


def test_register_get_and_errors():
    reg: Registry[int] = Registry("widget", "navbench.tests.none")
    reg.register("a", 1, "the first")
    assert reg.get("a") == 1 and "a" in reg and reg.names() == ["a"]
    with pytest.raises(ValueError, match="already registered"):
        reg.register("a", 2)
    reg.register("a", 3, replace=True)
    assert reg.get("a") == 3
    with pytest.raises(KeyError, match="unknown widget 'b'; known: a"):
        reg.get("b")


def test_entry_point_plugins_are_loaded(tmp_path, monkeypatch):
    # A fake installed distribution declaring an entry point in the group.
    (tmp_path / "fake_nav_plugin.py").write_text(
        textwrap.dedent(
            '''
            def make_env(num_envs=1, **params):
                """A plugin environment for tests."""
                return ("plugin-env", num_envs, params)
            '''
        )
    )
    dist = tmp_path / "fake_nav_plugin-1.0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: fake-nav-plugin\nVersion: 1.0\n")
    (dist / "entry_points.txt").write_text(
        "[navbench.tests.plugins]\nPluginNav-v0 = fake_nav_plugin:make_env\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    reg: Registry[object] = Registry("env", "navbench.tests.plugins")
    assert "PluginNav-v0" in reg.names()
    entry = reg.entry("PluginNav-v0")
    assert entry.description == "A plugin environment for tests."
    assert entry.value(num_envs=3) == ("plugin-env", 3, {})
    sys.modules.pop("fake_nav_plugin", None)


def test_a_plugin_that_takes_a_built_in_name_is_refused_in_one_line(tmp_path, monkeypatch):
    (tmp_path / "fake_shadow_plugin.py").write_text("def td3():\n    return 'not navbench td3'\n")
    dist = tmp_path / "fake_shadow_plugin-1.0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: fake-shadow\nVersion: 1.0\n")
    (dist / "entry_points.txt").write_text(
        "[navbench.tests.shadow]\ntd3 = fake_shadow_plugin:td3\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    reg: Registry[str] = Registry("algorithm", "navbench.tests.shadow")
    reg.register("td3", "navbench's td3")
    with pytest.warns(UserWarning) as caught:
        assert reg.get("td3") == "navbench's td3"  # the built-in stays
    (warning,) = caught
    message = str(warning.message)
    assert "\n" not in message and "skipping algorithm plugin 'td3'" in message
    assert "register it under another name" in message
    sys.modules.pop("fake_shadow_plugin", None)
