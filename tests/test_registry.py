"""The registry, including plugins declared through entry points."""

import sys
import textwrap

import pytest

from navbench.registry import Registry
from tests.fake_plugins import install_fake_plugin

GROUP, SHADOW = "navbench.tests.plugins", "navbench.tests.shadow"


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
    source = textwrap.dedent(
        '''
        def make_env(num_envs=1, **params):
            """A plugin environment for tests."""
            return ("plugin-env", num_envs, params)
        '''
    )
    entries = {"PluginNav-v0": "fake_nav_plugin:make_env"}
    install_fake_plugin(tmp_path, monkeypatch, "fake_nav_plugin", source, GROUP, entries)
    reg: Registry[object] = Registry("env", GROUP)
    assert "PluginNav-v0" in reg.names()
    entry = reg.entry("PluginNav-v0")
    assert entry.description == "A plugin environment for tests."
    assert entry.value(num_envs=3) == ("plugin-env", 3, {})
    sys.modules.pop("fake_nav_plugin", None)


def test_a_plugin_that_takes_a_built_in_name_is_refused_in_one_line(tmp_path, monkeypatch):
    source = "def td3():\n    return 'not navbench td3'\n"
    entries = {"td3": "fake_shadow_plugin:td3"}
    install_fake_plugin(tmp_path, monkeypatch, "fake_shadow_plugin", source, SHADOW, entries)
    reg: Registry[str] = Registry("algorithm", SHADOW)
    reg.register("td3", "navbench's td3")
    with pytest.warns(UserWarning) as caught:
        assert reg.get("td3") == "navbench's td3"  # the built-in stays
    (warning,) = caught
    message = str(warning.message)
    assert "\n" not in message and "skipping algorithm plugin 'td3'" in message
    assert "register it under another name" in message
