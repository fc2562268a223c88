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
