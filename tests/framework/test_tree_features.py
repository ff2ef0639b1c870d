"""BT.CPP tree-file features: anonymous trees, includes, --main-tree, --set, structured literals,
and `tree convert` keeping what a Groot2 user wrote."""

from __future__ import annotations

from pathlib import Path

import pytest
from tree_test_catalog import fake_catalog

from capermoma_bt import cli
from capermoma_bt.errors import UserError
from capermoma_bt.framework.builder import build_tree
from capermoma_bt.framework.catalog import NodeCatalog, NodeSpec, PortSpec, convert_literal
from capermoma_bt.framework.control_specs import CONTROL_NODES
from capermoma_bt.framework.treefile import convert, load_tree
from capermoma_bt.framework.validate import validate
from capermoma_bt.framework.xml_dump import dump_xml
from capermoma_bt.framework.xml_io import load_xml
from capermoma_bt.framework.yaml_io import dump_yaml, load_yaml
from capermoma_bt.testing import catalog_with, clock_context


def write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def run_doc(doc, external=None):
    context, clock = clock_context(seed=0)
    built = build_tree(doc, catalog_with(), {}, context, external=external)
    for _ in range(20):
        built.tree.tick()
        clock.advance(0.1)
        if built.root.status.name != "RUNNING":
            break
    return built


# ---- anonymous trees ---------------------------------------------------------------------------------


def test_a_behavior_tree_without_id_loads_runs_and_is_written_back_without_one():
    doc = load_xml('<root BTCPP_format="4">\n  <BehaviorTree>\n    <Script code="x := 3"/>\n  </BehaviorTree>\n</root>')
    assert list(doc.trees) == ["BehaviorTree_0"] and doc.main.id == "BehaviorTree_0"
    assert run_doc(doc).blackboard.get("/x") == 3
    assert "<BehaviorTree>" in dump_xml(doc) and load_xml(dump_xml(doc)) == doc


# ---- includes ----------------------------------------------------------------------------------------


def test_include_is_relative_to_the_including_file_and_its_trees_can_be_subtrees(tmp_path):
    write(
        tmp_path / "sub" / "parts.xml",
        '<root BTCPP_format="4">\n  <include path="deeper.xml"/>\n'
        '  <BehaviorTree ID="Part"><SubTree ID="Deep"/></BehaviorTree>\n</root>',
    )
    write(
        tmp_path / "sub" / "deeper.xml",
        '<root BTCPP_format="4">\n  <BehaviorTree ID="Deep"><Script code="@deep := 1"/></BehaviorTree>\n</root>',
    )
    main = write(
        tmp_path / "main.xml",
        '<root BTCPP_format="4">\n  <include path="sub/parts.xml"/>\n'
        '  <BehaviorTree ID="Main"><SubTree ID="Part"/></BehaviorTree>\n</root>',
    )
    doc = load_tree(main)
    assert set(doc.trees) == {"Main", "Part", "Deep"} and doc.main.id == "Main"  # the file's only own tree
    assert validate(doc, NodeCatalog(CONTROL_NODES)) == []
    assert run_doc(doc).blackboard.get("/deep") == 1
    # converting keeps the include, not a copy of the included trees
    out = tmp_path / "main.yaml"
    convert(main, out)
    text = out.read_text()
    assert "include: [sub/parts.xml]" in text and "Deep" not in text
    assert set(load_tree(out).trees) == {"Main", "Part", "Deep"}


def test_include_problems_are_one_line_each(tmp_path):
    write(tmp_path / "a.xml", '<root BTCPP_format="4">\n  <include path="b.xml"/>\n</root>')
    write(tmp_path / "b.xml", '<root BTCPP_format="4">\n  <include path="a.xml"/>\n</root>')
    with pytest.raises(UserError, match=r"b.xml:2:12: include cycle: a.xml -> b.xml -> a.xml"):
        load_tree(tmp_path / "a.xml")
    write(tmp_path / "m.xml", '<root BTCPP_format="4">\n  <include path="gone.xml"/>\n</root>')
    with pytest.raises(UserError, match=r"m.xml:2:12: included file 'gone.xml' does not exist"):
        load_tree(tmp_path / "m.xml")
    write(tmp_path.parent / "outside.xml", '<root BTCPP_format="4"/>')
    write(tmp_path / "e.xml", '<root BTCPP_format="4">\n  <include path="../outside.xml"/>\n</root>')
    with pytest.raises(UserError, match=r"e.xml:2:12: <include path=\"../outside.xml\"> leaves the allowed folders"):
        load_tree(tmp_path / "e.xml")


def test_yaml_files_include_too(tmp_path):
    write(tmp_path / "lib.yaml", "trees:\n  Lib:\n    root: AlwaysSuccess\n")
    doc = load_tree(
        write(tmp_path / "m.yaml", "main_tree: M\ninclude: [lib.yaml]\ntrees:\n  M:\n    root: {SubTree: {ID: Lib}}\n")
    )
    assert set(doc.trees) == {"M", "Lib"}


# ---- main tree and external entries ------------------------------------------------------------------

TWO_TREES = (
    '<root BTCPP_format="4" main_tree_to_execute="A">\n'
    '  <BehaviorTree ID="A"><Script code="who := \'A\'"/></BehaviorTree>\n'
    '  <BehaviorTree ID="B"><Sequence><Script code="who := \'B\'"/>'
    '<Timeout msec="{limit}"><Sleep msec="100"/></Timeout></Sequence></BehaviorTree>\n</root>\n'
)


def test_main_tree_and_set_pick_the_tree_and_type_the_entries(tmp_path, capsys):
    path = write(tmp_path / "two.xml", TWO_TREES)
    assert run_doc(load_tree(path), external={"limit": "500"}).blackboard.get("/who") == "A"
    built = run_doc(load_tree(path, main_tree="B"), external={"limit": "500"})
    assert built.blackboard.get("/who") == "B" and built.root.status.name == "SUCCESS"
    assert cli.main(["tree", "validate", str(path), "--main-tree", "B", "--set", "limit=soon"]) == 2
    assert (
        "Timeout reads {limit} as int (port 'msec'), but its value 'soon' (given with --set limit=soon) "
        "does not convert" in capsys.readouterr().out
    )
    assert cli.main(["tree", "validate", str(path), "--main-tree", "b"]) == 2
    assert "main tree 'b' is not defined; did you mean 'B'?" in capsys.readouterr().out
    assert (
        cli.main(["run", str(path), "--main-tree", "B", "--set", "limit=500", "--viz", "none", "--out", str(tmp_path)])
        == 0
    )
    assert cli.main(["run", str(path), "--set", "novalue"]) == 2
    assert "--set 'novalue': write KEY=VALUE" in capsys.readouterr().err


def test_structured_literals_follow_convertfromstring():
    class Point:
        def __init__(self, x: float, y: float) -> None:
            self.x, self.y = x, y

        @classmethod
        def from_string(cls, text: str) -> Point:
            x, y = (float(p) for p in text.split(";"))
            return cls(x, y)

    point = convert_literal("1.5;-2", Point)
    assert (point.x, point.y) == (1.5, -2.0)
    assert convert_literal("1;2;3", list[int]) == [1, 2, 3]
    assert convert_literal("a;b", list[str]) == ["a", "b"]
    catalog = NodeCatalog((*CONTROL_NODES, NodeSpec("GoTo", "Action", {"goal": PortSpec("goal", "input", Point)})))
    doc = load_xml(
        '<root BTCPP_format="4"><BehaviorTree ID="M"><GoTo goal="1;x"/></BehaviorTree></root>', source="p.xml"
    )
    assert [d.message for d in validate(doc, catalog)] == ["port 'goal' of GoTo is Point: '1;x' is not a valid Point"]


# ---- convert keeps what a Groot2 user wrote ------------------------------------------------------------

GROOT = """<?xml version="1.0" encoding="UTF-8"?>
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <!-- look first, then grab -->
    <Sequence _description="the whole task">
      <Explore target_label="cup"/>
      <Wait msec="100"/>
    </Sequence>
  </BehaviorTree>
  <TreeNodesModel>
    <Action ID="Wait">
      <input_port name="msec" type="unsigned int" default="1000">how long</input_port>
    </Action>
    <Action ID="Explore">
      <input_port name="target_label" type="std::string"/>
    </Action>
    <Condition ID="NotInstalled"/>
  </TreeNodesModel>
</root>
"""


def test_convert_keeps_the_files_own_models_descriptions_and_comments(tmp_path):
    src = write(tmp_path / "g.xml", GROOT)
    yaml_path = tmp_path / "g.yaml"
    convert(src, yaml_path, fake_catalog())
    text = yaml_path.read_text()
    assert "      # look first, then grab\n      Sequence:\n        _description: the whole task\n" in text
    assert "NotInstalled:" in text and "msec: {direction: input, type: unsigned int, default: 1000" in text
    back = tmp_path / "back.xml"
    convert(yaml_path, back, fake_catalog())
    xml = back.read_text()
    assert "<!-- look first, then grab -->" in xml and '_description="the whole task"' in xml
    # the file's own model of Explore is written, not the installed one (other ports) under the same ID
    assert xml.count('ID="Explore"') == 1 and 'name="target_label" type="std::string"' in xml
    assert '<Condition ID="NotInstalled"/>' in xml
    doc = load_tree(back)
    assert [m.id for m in doc.node_models] == ["Wait", "Explore", "NotInstalled"]
    assert doc.trees["Main"].root.description == "the whole task"
    assert load_yaml(dump_yaml(doc)).node_models == doc.node_models


def test_scripts_may_write_and_and_unescaped_as_behaviortree_cpp_accepts_it():
    text = (
        '<root BTCPP_format="4">\n  <BehaviorTree ID="M">\n'
        '    <ScriptCondition name="a &amp; b" code="x == 1 && y == 2 && (z ==)"/>\n'
        "  </BehaviorTree>\n</root>\n"
    )
    doc = load_xml(text, source="amp.xml")
    node = doc.trees["M"].root
    assert node.name == "a & b" and node.params["code"] == "x == 1 && y == 2 && (z ==)"
    # the error is where the user wrote it, not where the escaped text would put it
    assert [str(d) for d in validate(doc, NodeCatalog(CONTROL_NODES))] == [
        "amp.xml:3:70: script in 'code' of ScriptCondition 'a & b': expected a value, found ')'; "
        "see the scripting language in docs/tree-files.md"
    ]
    assert load_xml(dump_xml(doc)) == doc  # written back escaped, loads the same


def test_a_pose_port_takes_x_y_theta_as_a_literal_on_the_standin(tmp_path):
    from capermoma_bt.framework.registry import load_plugins
    from capermoma_bt.testing import run_snippet

    result, robot = run_snippet(tmp_path, '<MoveBase goal="0.4;-0.2;0.5"/>', max_sim_time=30)
    assert result.outcome == "SUCCESS"
    pose = robot.base_pose()
    assert abs(pose.x - 0.4) < 0.06 and abs(pose.y + 0.2) < 0.06 and abs(pose.theta - 0.5) < 0.06
    bad = write(
        tmp_path / "bad.xml", '<root BTCPP_format="4"><BehaviorTree ID="M"><MoveBase goal="1;x"/></BehaviorTree></root>'
    )
    assert [d.message for d in validate(load_tree(bad), load_plugins().catalog())] == [
        "port 'goal' of MoveBase is Pose2D: '1;x' is not a valid Pose2D (write x;y;theta, e.g. 1.0;2.0;0.5)"
    ]
