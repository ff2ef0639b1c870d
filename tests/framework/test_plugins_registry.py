"""Plugin loading: entry points (faked), duplicates, import failures, the CAPERMOMA_PLUGINS filter, hooks."""

from __future__ import annotations

import importlib.metadata
import json
from dataclasses import dataclass
from typing import Any

import pytest

from capermoma_bt import cli
from capermoma_bt.errors import UserError
from capermoma_bt.framework import registry
from capermoma_bt.framework.hookspecs import hookimpl
from capermoma_bt.framework.skill import InputPort, Skill, Status


class Alpha(Skill):
    """Alpha skill."""

    ports = (InputPort("level", int, default=2, description="how much"),)

    def step(self) -> Status:
        return Status.SUCCESS


class Beta(Skill):
    """Beta skill."""

    def step(self) -> Status:
        return Status.SUCCESS


class Detector:
    """A stand-in for a later plugin kind's base class."""


class ColourDetector(Detector):
    pass


@dataclass
class FakeDist:
    name: str
    version: str = "1.0"


@dataclass
class FakeEntryPoint:
    name: str
    obj: Any
    group: str = registry.SKILLS_GROUP
    dist: FakeDist | None = None

    @property
    def value(self) -> str:
        return f"fake_module:{self.name}"

    def load(self) -> Any:
        if isinstance(self.obj, BaseException):
            raise self.obj
        return self.obj


@pytest.fixture
def fake_eps(monkeypatch):
    """Replace the installed entry points with a list the test fills."""
    eps: list[FakeEntryPoint] = []

    def entry_points(**params):
        group = params.get("group")
        return [ep for ep in eps if group is None or ep.group == group]

    monkeypatch.setattr(importlib.metadata, "entry_points", entry_points)
    monkeypatch.delenv(registry.ENV_VAR, raising=False)
    return eps


def test_skills_from_entry_points_with_distribution_and_version(fake_eps):
    fake_eps += [
        FakeEntryPoint("Alpha", Alpha, dist=FakeDist("dist-a", "2.1")),
        FakeEntryPoint("Beta", Beta, dist=FakeDist("dist-b")),
    ]
    plugins = registry.load_plugins()
    assert list(plugins.skills) == ["Alpha", "Beta"]
    assert plugins.skill_classes() == {"Alpha": Alpha, "Beta": Beta}
    catalog = plugins.catalog()
    assert {"Sequence", "RecoveryNode", "Timeout", "Alpha", "Beta"} <= set(catalog)
    spec = catalog["Alpha"]
    assert (spec.distribution, spec.version, spec.description) == ("dist-a", "2.1", "Alpha skill.")
    assert spec.ports["level"].default == 2
    assert plugins.warnings == []


def test_two_distributions_claiming_one_name_is_a_clash_reported_once_naming_both(fake_eps, monkeypatch):
    monkeypatch.delenv(registry.PREFER_VAR, raising=False)
    fake_eps += [
        FakeEntryPoint("Alpha", Alpha, dist=FakeDist("dist-a", "1.0")),
        FakeEntryPoint("Alpha", Beta, dist=FakeDist("dist-b", "3.0")),
        FakeEntryPoint("Beta", Beta, dist=FakeDist("dist-b", "3.0")),
    ]
    with pytest.warns(registry.PluginLoadWarning) as caught:
        plugins = registry.load_plugins()
    messages = [str(w.message) for w in caught]
    assert len(messages) == 1
    message = messages[0]
    assert "'Alpha' is claimed by two distributions" in message
    assert "dist-a 1.0 (fake_module:Alpha)" in message and "dist-b 3.0 (fake_module:Alpha)" in message
    assert "'dist-a:Alpha' or 'dist-b:Alpha'" in message and "CAPERMOMA_PREFER" in message
    assert "CAPERMOMA_PLUGINS" in message
    catalog = plugins.catalog()
    assert "Alpha" not in catalog and "Beta" in catalog  # the clash stops only trees that use it
    assert catalog.clash("Alpha").origins() == "dist-a 1.0 and dist-b 3.0"
    assert catalog["dist-b:Alpha"].cls is Beta and catalog["Dist_A:Alpha"].cls is Alpha


def test_a_preference_settles_a_clash(fake_eps, monkeypatch):
    fake_eps += [
        FakeEntryPoint("Alpha", Alpha, dist=FakeDist("dist-a", "1.0")),
        FakeEntryPoint("Alpha", Beta, dist=FakeDist("dist-b", "3.0")),
    ]
    monkeypatch.setenv(registry.PREFER_VAR, "Alpha=dist-b")
    assert registry.load_plugins().skill_classes() == {"Alpha": Beta}
    monkeypatch.setenv(registry.PREFER_VAR, "dist_a")
    assert registry.load_plugins().skill_classes() == {"Alpha": Alpha}


def test_the_same_distribution_seen_twice_is_not_a_conflict(fake_eps):
    fake_eps += [
        FakeEntryPoint("Alpha", Alpha, dist=FakeDist("dist-a")),
        FakeEntryPoint("Alpha", Alpha, dist=FakeDist("Dist_A")),
    ]
    assert list(registry.load_plugins().skills) == ["Alpha"]


def test_failing_import_warns_naming_it_and_the_others_keep_working(fake_eps):
    fake_eps += [
        FakeEntryPoint(
            "Broken", ModuleNotFoundError("No module named 'torchvisionx'\nmore"), dist=FakeDist("dist-broken", "0.3")
        ),
        FakeEntryPoint("Alpha", Alpha, dist=FakeDist("dist-a")),
    ]
    with pytest.warns(registry.PluginLoadWarning) as caught:
        plugins = registry.load_plugins()
    assert list(plugins.skills) == ["Alpha"]
    message = str(caught[0].message)
    assert message == (
        "capermoma_bt.skills entry point 'Broken' = fake_module:Broken of dist-broken 0.3 "
        "failed to import and is skipped: ModuleNotFoundError: No module named 'torchvisionx'"
    )
    assert plugins.warnings == [message]


def test_an_entry_point_that_is_no_skill_is_skipped_with_a_warning(fake_eps):
    class NoStep(Skill):
        pass

    fake_eps += [
        FakeEntryPoint("Thing", object(), dist=FakeDist("d1")),
        FakeEntryPoint("NoStep", NoStep, dist=FakeDist("d2")),
        FakeEntryPoint("Beta", Beta, dist=FakeDist("d3")),
    ]
    with pytest.warns(registry.PluginLoadWarning) as caught:
        plugins = registry.load_plugins()
    assert list(plugins.skills) == ["Beta"]
    texts = sorted(str(w.message) for w in caught)
    assert "is skipped: 'NoStep' (" in texts[0] and "does not define step()" in texts[0]
    assert "'Thing'" in texts[1] and "not a subclass of capermoma_bt.framework.skill.Skill" in texts[1]


def test_env_filter_limits_distributions_and_normalises_names(fake_eps, monkeypatch):
    fake_eps += [
        FakeEntryPoint("Alpha", Alpha, dist=FakeDist("dist-a")),
        FakeEntryPoint("Beta", Beta, dist=FakeDist("dist-b")),
    ]
    monkeypatch.setenv(registry.ENV_VAR, " Dist_B ")
    assert list(registry.load_plugins().skills) == ["Beta"]
    monkeypatch.setenv(registry.ENV_VAR, "dist-a,dist-b")
    assert list(registry.load_plugins().skills) == ["Alpha", "Beta"]
    monkeypatch.setenv(registry.ENV_VAR, "")
    assert list(registry.load_plugins().skills) == ["Alpha", "Beta"]


def test_env_filter_lets_both_of_a_conflict_be_chosen_between(fake_eps, monkeypatch):
    fake_eps += [
        FakeEntryPoint("Alpha", Alpha, dist=FakeDist("dist-a")),
        FakeEntryPoint("Alpha", Beta, dist=FakeDist("dist-b")),
    ]
    monkeypatch.setenv(registry.ENV_VAR, "dist-b")
    assert registry.load_plugins().skill_classes() == {"Alpha": Beta}


def test_unknown_name_in_env_filter_is_a_user_error(fake_eps, monkeypatch):
    fake_eps += [FakeEntryPoint("Alpha", Alpha, dist=FakeDist("dist-a"))]
    monkeypatch.setenv(registry.ENV_VAR, "dist-a,dist-typo")
    with pytest.raises(
        UserError,
        match=r"'dist-typo' is not an installed plugin distribution; did you mean 'dist-a'\? \(installed: dist-a\)",
    ):
        registry.load_plugins()


def test_load_group_is_generic(fake_eps):
    fake_eps += [
        FakeEntryPoint("colour", ColourDetector, group=registry.DETECTORS_GROUP, dist=FakeDist("det")),
        FakeEntryPoint("bogus", Alpha, group=registry.DETECTORS_GROUP, dist=FakeDist("det")),
        FakeEntryPoint("Alpha", Alpha, dist=FakeDist("dist-a")),
    ]
    with pytest.warns(registry.PluginLoadWarning, match="'bogus'.*not a subclass of .*Detector"):
        found = registry.load_group(registry.DETECTORS_GROUP, Detector)
    assert list(found) == ["colour"]
    entry = found["colour"]
    assert (entry.obj, entry.distribution, entry.version, entry.group) == (
        ColourDetector,
        "det",
        "1.0",
        registry.DETECTORS_GROUP,
    )


def test_register_skills_hook_adds_skills_and_clashes_like_entry_points(fake_eps):
    class Plugin:
        @hookimpl
        def capermoma_register_skills(self, registry):
            registry.add("Gamma", Beta)

    pm = registry.plugin_manager()
    plugin = Plugin()
    pm.register(plugin)
    fake_eps += [FakeEntryPoint("Alpha", Alpha, dist=FakeDist("dist-a"))]
    plugins = registry.load_plugins(pm)
    assert plugins.skill_classes() == {"Alpha": Alpha, "Gamma": Beta}
    assert plugins.skills["Gamma"].distribution == registry.IN_CODE

    fake_eps += [FakeEntryPoint("Gamma", Alpha, dist=FakeDist("dist-g"))]
    with pytest.warns(registry.PluginLoadWarning, match="'Gamma' is claimed by two distributions"):
        plugins = registry.load_plugins(pm)
    assert "Gamma" in plugins.clashes and "Gamma" not in plugins.catalog()
    pm.unregister(plugin)


def test_hook_modules_from_entry_points_are_registered(fake_eps):
    class Hooks:
        @hookimpl
        def capermoma_register_skills(self, registry):
            registry.add("FromHook", Alpha)

    fake_eps += [FakeEntryPoint("hooks", Hooks(), group=registry.HOOKS_GROUP, dist=FakeDist("dist-h", "0.9"))]
    plugins = registry.load_plugins()
    assert plugins.skills["FromHook"].distribution == "dist-h"
    assert plugins.skills["FromHook"].version == "0.9"
    assert plugins.hooks.get_plugin("dist-h:hooks") is not None


def test_a_skill_named_like_a_built_in_node_does_not_replace_it_unless_preferred(fake_eps, monkeypatch):
    monkeypatch.delenv(registry.PREFER_VAR, raising=False)
    fake_eps += [FakeEntryPoint("Sequence", Alpha, dist=FakeDist("dist-a"))]
    with pytest.warns(
        registry.PluginLoadWarning,
        match="'Sequence' is claimed by two distributions: capermoma-bt.* dist-a .*the built-in node is used",
    ):
        plugins = registry.load_plugins()
    catalog = plugins.catalog()
    assert catalog["Sequence"].kind == "Control" and catalog["dist-a:Sequence"].cls is Alpha
    assert "Sequence" not in plugins.skill_classes()
    monkeypatch.setenv(registry.PREFER_VAR, "Sequence=dist-a")
    assert registry.load_plugins().catalog()["Sequence"].cls is Alpha


# ---- the command, on the distributions really installed (plugins/core and plugins/example) ------


def test_plugins_list_json_lists_core_and_example_skills(capsys, monkeypatch):
    monkeypatch.setenv(registry.ENV_VAR, "")
    assert cli.main(["plugins", "list", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    by_id = {row["id"]: row for row in data["plugins"]}
    assert {
        "MoveBase",
        "MoveJoints",
        "OpenGripper",
        "CloseGripper",
        "Wait",
        "Log",
        "CheckBlackboard",
        "CountTicks",
    } <= set(by_id)
    assert by_id["MoveBase"]["distribution"] == "capermoma-bt-core-skills"
    assert by_id["CountTicks"]["distribution"] == "capermoma-bt-example"
    assert by_id["CountTicks"]["version"] == "0.1.0"
    ports = {p["name"]: p for p in by_id["CountTicks"]["ports"]}
    assert ports["ticks"] == {
        "name": "ticks",
        "direction": "input",
        "type": "int",
        "default": "3",
        "required": False,
        "description": "how many ticks to count (at least 1)",
    }
    assert ports["count"]["direction"] == "output"
    assert by_id["CheckBlackboard"]["kind"] == "Condition"


def test_plugins_option_limits_what_loads(capsys, monkeypatch):
    monkeypatch.setenv(registry.ENV_VAR, "")
    assert cli.main(["--plugins", "capermoma-bt-example", "plugins", "list", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert [row["id"] for row in data["plugins"]] == ["CountTicks"]
    assert cli.main(["--plugins", "no-such-dist", "plugins", "list"]) == 2
    assert "'no-such-dist' is not an installed plugin distribution" in capsys.readouterr().err


def test_plugins_list_table_and_other_groups(capsys, monkeypatch):
    monkeypatch.setenv(registry.ENV_VAR, "")
    assert cli.main(["plugins", "list"]) == 0
    out = capsys.readouterr().out
    assert "MoveBase" in out and "capermoma-bt-core-skills" in out and "← x: float" in out
    assert cli.main(["plugins", "list", "--group", registry.DETECTORS_GROUP, "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["group"] == registry.DETECTORS_GROUP
