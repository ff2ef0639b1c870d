"""Skills at run time: ports and remapping through SubTrees, exceptions, budgets, the builder."""

from __future__ import annotations

import numpy as np
import pytest
from py_trees.common import Status
from runtime_helpers import TEST_SKILLS, Forever, load_xml_text, make_catalog

from capermoma_bt.errors import UserError, ValidationError
from capermoma_bt.framework.builder import build_tree
from capermoma_bt.framework.clock import SimClock
from capermoma_bt.framework.context import SkillContext
from capermoma_bt.framework.model import NodeModel, TreeDefinition, TreeDocument
from capermoma_bt.framework.skill import (
    LAST_FAILURE_KEY,
    InputPort,
    OutputPort,
    PortError,
    Skill,
    check_skill_class,
    summarize_value,
)
from capermoma_bt.testing import clock_context


def context(clock=None) -> SkillContext:
    return clock_context(seed=7, clock=clock)[0]


def build(tmp_path, body, clock=None, main="Main"):
    doc = load_xml_text(tmp_path, body, main=main)
    return build_tree(doc, make_catalog(), TEST_SKILLS, context(clock))


def run_ticks(built, clock=None, n=1):
    for _ in range(n):
        built.tree.tick()
        if clock is not None:
            clock.advance(0.1)
    return built.root.status


# ---- the Skill API ----------------------------------------------------------------------------


def test_spec_from_class_declaration():
    class Explore(Skill):
        """Explore until the target is seen.

        More text that is not the description.
        """

        ports = (
            InputPort("target_label", str, description="label to find"),
            InputPort("min_score", float, default=0.6, description="lowest score"),
            OutputPort("target_point", object, description="first 3-D estimate"),
        )
        budget_s = 30.0

        def step(self):
            return Status.SUCCESS

    spec = Explore.spec("Explore", distribution="d", version="1.2")
    assert (spec.id, spec.kind, spec.description) == ("Explore", "Action", "Explore until the target is seen.")
    assert list(spec.ports) == ["target_label", "min_score", "target_point", "budget_s"]
    assert spec.ports["target_label"].required and not spec.ports["min_score"].required
    assert spec.ports["min_score"].default == 0.6
    assert spec.ports["target_point"].direction == "output"
    assert spec.ports["budget_s"].default == 30.0
    assert (spec.distribution, spec.version, spec.max_children) == ("d", "1.2", 0)


def test_check_skill_class_reasons():
    class NoStep(Skill):
        pass

    class Twice(Skill):
        ports = (InputPort("a"), InputPort("a"))

        def step(self):
            return Status.SUCCESS

    with pytest.raises(TypeError, match="does not define step"):
        check_skill_class(NoStep, "NoStep")
    with pytest.raises(TypeError, match="twice"):
        check_skill_class(Twice, "Twice")
    with pytest.raises(TypeError, match="not a subclass"):
        check_skill_class(object, "X")


def test_summaries_are_json_safe_and_short():
    assert summarize_value(np.zeros((480, 640), dtype=np.float32)) == {"shape": [480, 640], "dtype": "float32"}
    assert summarize_value(np.float64(2.5)) == 2.5
    assert summarize_value([1, 2.0, "a"]) == [1, 2.0, "a"]
    assert summarize_value(float("nan")) == "nan"
    assert summarize_value("x" * 200).endswith("…") and len(summarize_value("x" * 200)) == 80
    assert summarize_value(list(range(100))) == {"type": "list", "len": 100}


# ---- ports and remapping -------------------------------------------------------------------------


def test_literal_default_and_blackboard_ports(tmp_path):
    built = build(
        tmp_path,
        """
      <BehaviorTree ID="Main"><Sequence>
        <Emit value="2.5" out="{a}"/>
        <Emit out="{b}"/>
        <Expect value="{a}" equals="2.5"/>
        <Expect value="{b}" equals="1.5"/>
      </Sequence></BehaviorTree>""",
    )
    assert run_ticks(built) == Status.SUCCESS
    assert built.blackboard.get("/a") == 2.5 and built.blackboard.get("/b") == 1.5


def test_subtree_scope_explicit_remap_and_literal(tmp_path):
    built = build(
        tmp_path,
        """
      <BehaviorTree ID="Main"><Sequence>
        <Emit value="3" out="{obj}"/>
        <SubTree ID="Child" name="Inner" target="{obj}" expected="3" result="{copied}"/>
        <Expect value="{copied}" equals="3"/>
      </Sequence></BehaviorTree>
      <BehaviorTree ID="Child"><Sequence>
        <Expect value="{target}" equals="{expected}"/>
        <Emit value="{target}" out="{result}"/>
        <Emit value="9" out="{private}"/>
      </Sequence></BehaviorTree>""",
    )
    assert run_ticks(built) == Status.SUCCESS
    bb = built.blackboard
    assert bb.get("/copied") == 3.0
    assert bb.get("/Sequence/Inner/private") == 9.0  # the subtree's own key, in its own scope
    assert "/private" not in bb and "/target" not in bb
    assert bb.get("/Sequence/Inner/expected") == "3"  # a literal remap seeds the child's key (a string)


def test_two_instances_of_one_subtree_do_not_share_keys(tmp_path):
    built = build(
        tmp_path,
        """
      <BehaviorTree ID="Main"><Sequence>
        <SubTree ID="W" name="One" v="1" r="{r1}"/>
        <SubTree ID="W" name="Two" v="2" r="{r2}"/>
      </Sequence></BehaviorTree>
      <BehaviorTree ID="W"><Sequence>
        <Emit value="{v}" out="{tmp}"/>
        <Emit value="{tmp}" out="{r}"/>
      </Sequence></BehaviorTree>""",
    )
    assert run_ticks(built) == Status.SUCCESS
    bb = built.blackboard
    assert (bb.get("/r1"), bb.get("/r2")) == (1.0, 2.0)
    assert bb.get("/Sequence/One/tmp") == 1.0 and bb.get("/Sequence/Two/tmp") == 2.0


def test_autoremap_maps_same_named_keys_but_not_private_ones(tmp_path):
    built = build(
        tmp_path,
        """
      <BehaviorTree ID="Main"><Sequence>
        <Emit value="4" out="{shared}"/>
        <SubTree ID="A" _autoremap="true"/>
        <Expect value="{back}" equals="4"/>
      </Sequence></BehaviorTree>
      <BehaviorTree ID="A"><Sequence>
        <Emit value="{shared}" out="{back}"/>
        <Emit value="5" out="{_own}"/>
      </Sequence></BehaviorTree>""",
    )
    assert run_ticks(built) == Status.SUCCESS
    assert "/_own" not in built.blackboard and built.blackboard.get("/Sequence/A/_own") == 5.0


def test_nested_subtree_remaps_chain_and_root_reference(tmp_path):
    built = build(
        tmp_path,
        """
      <BehaviorTree ID="Main"><Sequence>
        <Emit value="6" out="{top}"/>
        <SubTree ID="Outer" mid="{top}"/>
        <Expect value="{deep}" equals="6"/>
      </Sequence></BehaviorTree>
      <BehaviorTree ID="Outer"><SubTree ID="Inner" low="{mid}"/></BehaviorTree>
      <BehaviorTree ID="Inner"><Emit value="{low}" out="{@deep}"/></BehaviorTree>""",
    )
    assert run_ticks(built) == Status.SUCCESS
    assert built.blackboard.get("/deep") == 6.0


def test_paths_are_unique_and_map_back_to_the_model(tmp_path):
    built = build(
        tmp_path,
        """
      <BehaviorTree ID="Main"><Sequence name="Root">
        <Emit/><Emit/><SubTree ID="S" name="Sub"/>
      </Sequence></BehaviorTree>
      <BehaviorTree ID="S"><Emit name="Leaf"/></BehaviorTree>""",
    )
    paths = [info.path for info in built.nodes]
    assert paths == ["Root", "Root/Emit[1]", "Root/Emit[2]", "Root/Sub", "Root/Sub/Leaf"]
    leaf = built.nodes[-1]
    assert leaf.tree_id == "S" and leaf.model.name == "Leaf" and leaf.model.location.line > 0
    assert built.path_of(built.node("Root/Sub/Leaf")) == "Root/Sub/Leaf"


def test_type_mismatch_on_the_blackboard_fails_the_node_with_reason(tmp_path):
    # The validator rejects this tree (object written, float read); values that arrive at run time
    # are checked again on read, which is what this test builds past the validator to see.
    doc = load_xml_text(
        tmp_path,
        """
      <BehaviorTree ID="Main"><Sequence>
        <Cloud points="{x}" counter="{n}"/>
        <Expect value="{x}" equals="1"/>
      </Sequence></BehaviorTree>""",
    )
    with pytest.raises(ValidationError, match="connect ports of the same type"):
        build_tree(doc, make_catalog(), TEST_SKILLS, context())
    built = build_tree(doc, make_catalog(), TEST_SKILLS, context(), validate=False)
    assert run_ticks(built) == Status.FAILURE
    failures, _, _ = built.events.drain()
    assert failures[0].node == "Sequence/Expect"
    assert failures[0].reason == "port 'value' wants a float but blackboard key '/x' holds a ndarray"


def test_reading_an_unset_key_fails_with_reason():
    doc = TreeDocument(
        trees={"M": TreeDefinition("M", NodeModel("Expect", params={"value": "{nothing}", "equals": "1"}))}
    )
    built = build_tree(doc, make_catalog(), TEST_SKILLS, context(), validate=False)
    built.tree.tick()
    assert built.root.status == Status.FAILURE
    assert built.events.failures[0].reason == (
        "input port 'value' reads blackboard key '/nothing', which holds no value yet"
    )


def test_port_errors_for_undeclared_ports():
    skill = Forever()
    with pytest.raises(RuntimeError, match="not bound"):
        skill.read("x")
    doc = TreeDocument(trees={"M": TreeDefinition("M", NodeModel("Emit"))})
    built = build_tree(doc, make_catalog(), TEST_SKILLS, context())
    emit = built.root.skill
    with pytest.raises(PortError, match="no port 'nope'"):
        emit.read("nope")
    with pytest.raises(PortError, match="is an input port"):
        emit.write("value", 1)


def test_unbound_output_is_recorded_without_a_key():
    doc = TreeDocument(trees={"M": TreeDefinition("M", NodeModel("Emit"))})
    built = build_tree(doc, make_catalog(), TEST_SKILLS, context())
    built.tree.tick()
    writes = built.blackboard.drain_writes()
    assert [(w.key, w.port, w.value) for w in writes] == [("", "out", 1.5)]


def test_validation_runs_before_anything_is_built(tmp_path):
    doc = load_xml_text(tmp_path, '<BehaviorTree ID="Main"><Emitt/></BehaviorTree>')
    with pytest.raises(ValidationError, match="Emitt"):
        build_tree(doc, make_catalog(), TEST_SKILLS, context())


def test_setup_failure_is_a_user_error_naming_the_node(tmp_path):
    class NeedsMap(Skill):
        def setup(self, ctx):
            self.map = ctx.services["map"]

        def step(self):
            return Status.SUCCESS

    catalog = make_catalog()
    catalog.add(NeedsMap.spec("NeedsMap"))
    doc = load_xml_text(tmp_path, '<BehaviorTree ID="Main"><NeedsMap/></BehaviorTree>')
    with pytest.raises(UserError, match=r"t.xml:2:\d+: skill 'NeedsMap' .* failed to set up: KeyError: 'map'"):
        build_tree(doc, catalog, {"NeedsMap": NeedsMap}, context())


def test_context_rng_is_the_only_randomness(tmp_path):
    body = '<BehaviorTree ID="Main"><Draw sample="{s}"/></BehaviorTree>'
    a = build(tmp_path, body)
    b = build(tmp_path, body)
    run_ticks(a), run_ticks(b)
    assert a.blackboard.get("/s") == b.blackboard.get("/s") == float(np.random.default_rng(7).uniform())


# ---- exceptions fail the node, not the program --------------------------------------------------


@pytest.mark.parametrize("where", ["start", "step"])
def test_exception_fails_the_node_and_a_fallback_acts(tmp_path, where):
    built = build(
        tmp_path,
        f"""
      <BehaviorTree ID="Main"><Fallback>
        <Boom where="{where}"/>
        <Emit out="{{fallback_ran}}"/>
      </Fallback></BehaviorTree>""",
    )
    assert run_ticks(built) == Status.SUCCESS
    assert built.blackboard.get("/fallback_ran") == 1.5
    failures, _, _ = built.events.drain()
    assert failures[0].node == "Fallback/Boom"
    assert failures[0].reason == f"{where}() raised RuntimeError: boom in {where}"
    assert "Traceback" in failures[0].exception and f"boom in {where}" in failures[0].exception
    assert built.blackboard.get(LAST_FAILURE_KEY) == {"node": "Fallback/Boom", "reason": failures[0].reason}


def test_exception_in_stop_is_recorded_and_the_status_stands(tmp_path):
    built = build(tmp_path, '<BehaviorTree ID="Main"><Boom where="stop"/></BehaviorTree>')
    assert run_ticks(built) == Status.SUCCESS
    assert built.events.failures[0].reason == "stop() raised RuntimeError: boom in stop"


# ---- budgets and halts ----------------------------------------------------------------------------


def test_class_budget_fails_with_timeout_on_sim_time(tmp_path):
    clock = SimClock()
    built = build(tmp_path, '<BehaviorTree ID="Main"><Slow/></BehaviorTree>', clock)
    statuses = []
    for _ in range(7):
        built.tree.tick()
        statuses.append(built.root.status)
        clock.advance(0.1)
    assert statuses == [Status.RUNNING] * 5 + [Status.FAILURE, Status.RUNNING]  # fails at 0.5 s, then restarts
    assert built.events.failures[0].reason == "timeout"
    assert built.root.skill.stopped == ["FAILURE"]


def test_budget_port_overrides_class_default(tmp_path):
    clock = SimClock()
    built = build(tmp_path, '<BehaviorTree ID="Main"><Slow budget_s="0.2"/></BehaviorTree>', clock)
    assert [run_ticks(built, clock) for _ in range(3)] == [Status.RUNNING, Status.RUNNING, Status.FAILURE]


def test_halting_a_running_skill_calls_stop_with_invalid_once(tmp_path):
    clock = SimClock()
    built = build(
        tmp_path,
        """
      <BehaviorTree ID="Main"><Timeout msec="200"><Forever/></Timeout></BehaviorTree>""",
        clock,
    )
    statuses = [run_ticks(built, clock) for _ in range(3)]
    assert statuses == [Status.RUNNING, Status.RUNNING, Status.FAILURE]
    forever = built.node("Timeout/Forever").skill
    assert forever.stopped == ["INVALID"]
    # a reset of the now idle node (the Timeout starting over) is no second stop
    run_ticks(built, clock)
    assert forever.stopped == ["INVALID"]


def test_condition_returning_running_fails():
    class Bad(Skill):
        kind = "Condition"

        def step(self):
            return Status.RUNNING

    catalog = make_catalog()
    catalog.add(Bad.spec("Bad"))
    built = build_tree(
        TreeDocument(trees={"M": TreeDefinition("M", NodeModel("Bad"))}), catalog, {"Bad": Bad}, context()
    )
    built.tree.tick()
    assert built.root.status == Status.FAILURE
    assert built.events.failures[0].reason == "a Condition must not return RUNNING"


def test_step_returning_a_non_status_fails():
    class Sloppy(Skill):
        def step(self):
            return True

    catalog = make_catalog()
    catalog.add(Sloppy.spec("Sloppy"))
    built = build_tree(
        TreeDocument(trees={"M": TreeDefinition("M", NodeModel("Sloppy"))}), catalog, {"Sloppy": Sloppy}, context()
    )
    built.tree.tick()
    assert built.root.status == Status.FAILURE
    assert built.events.failures[0].reason.startswith("step() returned True")
