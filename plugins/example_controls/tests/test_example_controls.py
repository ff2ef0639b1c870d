"""The example control/decorator plugin, tested as its author would: installed, listed, and in a tree."""

from __future__ import annotations

import json

from capermoma_bt import cli
from capermoma_bt.framework.builder import build_tree
from capermoma_bt.framework.registry import load_plugins
from capermoma_bt.framework.skill import Status
from capermoma_bt.framework.xml_io import load_xml
from capermoma_bt.testing import standin_context

DIST = "capermoma-bt-example-controls"


def build(body: str):
    plugins = load_plugins()
    context, robot = standin_context(seed=0)
    doc = load_xml(f'<root BTCPP_format="4"><BehaviorTree ID="M">{body}</BehaviorTree></root>', source="t.xml")
    return build_tree(doc, plugins.catalog(), plugins.skill_classes(), context), robot


def tick(built, robot, n=1):
    for _ in range(n):
        built.tree.tick()
        robot.step(0.1)
    return built.root.status


def test_the_nodes_are_in_the_catalogue_with_their_distribution():
    catalog = load_plugins().catalog()
    assert (catalog["RoundRobin"].kind, catalog["RoundRobin"].distribution) == ("Control", DIST)
    assert (catalog["RateController"].kind, catalog["RateController"].max_children) == ("Decorator", 1)
    assert catalog["RateController"].ports["hz"].default == 10.0
    assert catalog.enums["GREEN"] == 3


def test_round_robin_moves_on_after_a_failure_and_starts_after_the_last_success():
    built, robot = build("""
      <RoundRobin>
        <ScriptCondition code="x == 1" _onSuccess="r := 1"/>
        <Script code="r := 2"/>
        <Script code="r := 3"/>
      </RoundRobin>""")
    built.blackboard.set("/x", 0)
    assert tick(built, robot) == Status.SUCCESS and built.blackboard.get("/r") == 2  # 1 failed, 2 ran
    assert tick(built, robot) == Status.SUCCESS and built.blackboard.get("/r") == 3  # starts after 2
    built.blackboard.set("/x", 1)
    assert tick(built, robot) == Status.SUCCESS and built.blackboard.get("/r") == 1  # wrapped around


def test_round_robin_fails_when_every_child_fails_in_one_tick():
    built, robot = build("<RoundRobin><AlwaysFailure/><AlwaysFailure/></RoundRobin>")
    assert tick(built, robot) == Status.FAILURE


def test_rate_controller_ticks_the_child_at_hz_on_the_sim_clock():
    built, robot = build("""
      <KeepRunningUntilFailure>
        <RateController hz="2"><Script code="n += 1"/></RateController>
      </KeepRunningUntilFailure>""")
    built.blackboard.set("/n", 0)
    tick(built, robot, 10)  # 1 s of sim time at 10 Hz: the child ran at t = 0 and 0.5 (and restarts)
    assert built.blackboard.get("/n") in (2, 3)
    assert built.blackboard.get("/n") < 10


def test_enums_of_the_plugin_work_in_scripts():
    built, robot = build('<Sequence><Script code="light := GREEN"/><ScriptCondition code="light == 3"/></Sequence>')
    assert tick(built, robot) == Status.SUCCESS


def test_plugins_list_shows_the_control_and_the_decorator(capsys, monkeypatch):
    monkeypatch.delenv("CAPERMOMA_PLUGINS", raising=False)
    assert cli.main(["plugins", "list", "--json"]) == 0
    rows = {row["id"]: row for row in json.loads(capsys.readouterr().out)["plugins"]}
    assert rows["RoundRobin"]["kind"] == "Control" and rows["RoundRobin"]["distribution"] == DIST
    assert rows["RateController"]["kind"] == "Decorator"
