"""The plugin host: entry points, allow/block lists, broken plugins, duplicates, "did you mean"."""

from __future__ import annotations

import json

import pytest
from conftest import make_plugin_dist, run_cli

from synbench import hookimpl
from synbench.errors import PluginError, UnknownNameError
from synbench.plugins import create_plugin_manager
from synbench.testing import FakeAgent, FakeAlgorithm

BROKEN = "import this_module_does_not_exist\n"
TYPO_HOOK = """
from synbench import hookimpl

@hookimpl
def register_algorithmz(register):
    pass
"""
RAISES = """
from synbench import hookimpl

@hookimpl
def register_metrics(register):
    raise RuntimeError("boom while registering")
"""


def test_first_party_plugins_load_through_entry_points():
    plugins = create_plugin_manager()
    assert {"sac", "td3"} <= set(plugins.algorithms.names())
    assert "halfcheetah" in plugins.agents
    assert {"rich", "md", "json"} <= set(plugins.reporters.names())
    assert {"performance", "energy", "energy_index"} <= set(plugins.metrics.names())
    sb3 = plugins.statuses["sb3"]
    assert (sb3.status, sb3.distribution) == ("ok", "synbench")
    assert sb3.version and sb3.registered["algorithms"] == ["sac", "td3", "sb3-ppo"]
    assert plugins.algorithms.plugin_of("sac") == "sb3"


def test_unknown_name_suggests_the_closest_one():
    plugins = create_plugin_manager()
    with pytest.raises(UnknownNameError, match=r"Unknown algorithm 'sca'\. Did you mean 'sac'\?.*td3"):
        plugins.algorithms.get("sca")


def test_duplicate_names_are_an_error_naming_both_plugins():
    class First:
        @hookimpl
        def register_algorithms(self, register):
            register(FakeAlgorithm())

    class Second:
        @hookimpl
        def register_algorithms(self, register):
            register(FakeAlgorithm())

    with pytest.raises(PluginError, match=r"'fake-algo' is registered by two plugins: '.*' and '.*'"):
        create_plugin_manager(load_entrypoints=False, extra=(First(), Second()))


def test_an_object_missing_protocol_members_is_refused():
    class Bad:
        @hookimpl
        def register_agents(self, register):
            register(type("Half", (), {"name": "half"})())

    with pytest.raises(PluginError, match=r"does not follow synbench\.api\.Agent: missing"):
        create_plugin_manager(load_entrypoints=False, extra=(Bad(),))


def test_broken_plugins_are_reported_not_fatal(tmp_path, on_sys_path):
    site = make_plugin_dist(
        tmp_path / "site",
        "synbench-broken",
        {"broken_import": BROKEN, "typo_hook": TYPO_HOOK, "raises_hook": RAISES},
        {"broken": "broken_import", "typo": "typo_hook", "raises": "raises_hook"},
    )
    on_sys_path(site)
    plugins = create_plugin_manager()
    broken = plugins.statuses["broken"]
    assert broken.status == "broken" and "ModuleNotFoundError" in broken.error
    assert plugins.statuses["typo"].status == "broken"
    assert "unknown hook 'register_algorithmz'" in plugins.statuses["typo"].error
    assert plugins.statuses["raises"].status == "broken"
    assert "boom while registering" in plugins.statuses["raises"].error
    assert "sac" in plugins.algorithms  # everything else still works


def test_allow_and_block_lists(monkeypatch, fake_plugin_path, on_sys_path):
    on_sys_path(fake_plugin_path)
    monkeypatch.setenv("SYNBENCH_DISABLE_PLUGINS", "sb3")
    plugins = create_plugin_manager()
    assert plugins.statuses["sb3"].status == "disabled" and "sac" not in plugins.algorithms
    assert "fake" in plugins.agents
    monkeypatch.delenv("SYNBENCH_DISABLE_PLUGINS")
    monkeypatch.setenv("SYNBENCH_LOAD_PLUGINS", "fakes")
    plugins = create_plugin_manager()
    assert plugins.statuses["mujoco"].status == "disabled"
    assert plugins.agents.names() == ["fake"]
    assert "performance" in plugins.metrics  # built-ins always load


def test_cli_lists_plugins_with_versions_and_broken_ones(tmp_path):
    site = make_plugin_dist(
        tmp_path / "site", "synbench-broken", {"broken_import": BROKEN}, {"broken": "broken_import"}
    )
    result = run_cli("plugins", "--json", pythonpath=site)
    assert result.returncode == 0, result.stderr
    listed = {entry["name"]: entry for entry in json.loads(result.stdout)}
    assert listed["sb3"]["status"] == "ok" and listed["sb3"]["version"]
    assert "halfcheetah" in listed["mujoco"]["registered"]["agents"]
    assert listed["broken"]["status"] == "broken"
    table = run_cli("plugins", pythonpath=site)
    assert table.returncode == 0 and "broken" in table.stdout and "sac, td3, sb3-ppo" in table.stdout


def test_fake_agent_passes_the_signal_check():
    from synbench.testing import check_agent_signals

    check_agent_signals(FakeAgent(), {"joints": 4})


def test_a_registry_is_indexed_by_name_as_get_is():
    from synbench.errors import UnknownNameError
    from synbench.testing import FakeAgent, FakeEnv

    plugins = create_plugin_manager(load_entrypoints=False)
    assert plugins.executors["local"] is plugins.executors.get("local")
    with pytest.raises(UnknownNameError, match="Did you mean 'local'"):
        plugins.executors["locale"]
    env = FakeAgent().make_env({})
    assert isinstance(env, FakeEnv) and env.unwrapped is env  # shaped like a real (unwrapped) env
