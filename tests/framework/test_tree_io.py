"""Tree files: XML and YAML loaders and dumpers, round trips, locations, safety, file handling."""

from __future__ import annotations

from pathlib import Path

import pytest
from tree_test_catalog import DATA, fake_catalog

from capermoma_bt.errors import UserError, ValidationError
from capermoma_bt.framework.model import NodeModel, SourceLocation, TreeDefinition, TreeDocument, TreePort
from capermoma_bt.framework.tree_common import TreeFileError
from capermoma_bt.framework.treefile import convert, load_tree, save_tree
from capermoma_bt.framework.xml_dump import dump_xml
from capermoma_bt.framework.xml_io import load_xml
from capermoma_bt.framework.yaml_io import dump_yaml, load_yaml

REMAP_XML = """<?xml version="1.0"?>
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main" _fullpath="Main" _description="editor notes">
    <Sequence name="pick" _uid="7">
      <Action ID="Explore" target_label="{target}"
              min_score="0.60" target_pose="{@object_pose}"/>
      <SubTree ID="Grasp" name="grasp it" target="{object_pose}" speed="fast"/>
      <SubTree ID="Grasp" _autoremap="true"/>
      <Condition ID="IsDetected" label="a &quot;quoted&quot; &amp; odd, value: #1"/>
      <Lift height="1e-2" verbose="True" _skipIf="done == true"/>
    </Sequence>
  </BehaviorTree>
  <BehaviorTree ID="Grasp">
    <Fallback>
      <GraspObject target_pose="{target}"/>
      <ForceFailure><AlwaysSuccess/></ForceFailure>
    </Fallback>
  </BehaviorTree>
  <BehaviorTree ID="Unused"/>
  <TreeNodesModel>
    <SubTree ID="Grasp">
      <input_port name="target" default="apple">what to grasp</input_port>
      <input_port name="speed"/>
      <output_port name="grasp">the grasp</output_port>
    </SubTree>
    <Action ID="Explore"><input_port name="target_label"/></Action>
  </TreeNodesModel>
</root>
"""


def _expected_remap_doc() -> TreeDocument:
    main = NodeModel(
        "Sequence",
        name="pick",
        children=[
            NodeModel(
                "Explore", params={"target_label": "{target}", "min_score": "0.60", "target_pose": "{@object_pose}"}
            ),
            NodeModel("SubTree", name="grasp it", params={"ID": "Grasp", "target": "{object_pose}", "speed": "fast"}),
            NodeModel("SubTree", params={"ID": "Grasp", "_autoremap": "true"}),
            NodeModel("IsDetected", params={"label": 'a "quoted" & odd, value: #1'}),
            NodeModel("Lift", params={"height": "1e-2", "verbose": "True", "_skipIf": "done == true"}),
        ],
    )
    grasp = NodeModel(
        "Fallback",
        children=[
            NodeModel("GraspObject", params={"target_pose": "{target}"}),
            NodeModel("ForceFailure", children=[NodeModel("AlwaysSuccess")]),
        ],
    )
    return TreeDocument(
        main_tree="Main",
        trees={
            "Main": TreeDefinition("Main", main),
            "Grasp": TreeDefinition(
                "Grasp",
                grasp,
                ports=[
                    TreePort("target", "input", "apple", "what to grasp"),
                    TreePort("speed"),
                    TreePort("grasp", "output", None, "the grasp"),
                ],
            ),
            "Unused": TreeDefinition("Unused", None),
        },
    )


def test_xml_loads_btcpp_v4_with_explicit_form_remapping_ports_and_drops_editor_attributes():
    doc = load_xml(REMAP_XML, source="pick.xml")
    assert doc == _expected_remap_doc()
    assert doc.source == "pick.xml"


def test_xml_records_line_and_column_of_elements_and_attributes():
    doc = load_xml(REMAP_XML, source="pick.xml")
    explore, subtree = doc.trees["Main"].root.children[:2]
    assert doc.location == SourceLocation("pick.xml", 2, 1)
    assert doc.trees["Main"].location == SourceLocation("pick.xml", 3, 3)
    assert doc.trees["Main"].root.location == SourceLocation("pick.xml", 4, 5)
    assert explore.location == SourceLocation("pick.xml", 5, 7)
    assert explore.param_locations == {
        "target_label": SourceLocation("pick.xml", 5, 28),
        "min_score": SourceLocation("pick.xml", 6, 15),
        "target_pose": SourceLocation("pick.xml", 6, 32),
    }
    assert subtree.param_locations["target"] == SourceLocation("pick.xml", 7, 43)


def test_yaml_records_line_and_column():
    doc = load_yaml(DATA / "demo.yaml")
    fetch = doc.trees["Fetch"]
    source = str(DATA / "demo.yaml")
    assert fetch.location == SourceLocation(source, 5, 3)
    assert fetch.root.location == SourceLocation(source, 7, 7)
    set_bb = fetch.root.children[0]
    assert set_bb.location == SourceLocation(source, 10, 13)
    assert set_bb.param_locations["output_key"] == SourceLocation(source, 10, 43)


@pytest.mark.parametrize("xml_text", [REMAP_XML, (DATA / "demo.xml").read_text()])
def test_xml_to_yaml_to_model_is_equal_and_yaml_to_xml_to_yaml_is_identical(xml_text):
    doc = load_xml(xml_text)
    yaml_text = dump_yaml(doc)
    from_yaml = load_yaml(yaml_text)
    assert from_yaml == doc
    xml_again = dump_xml(from_yaml)
    assert load_xml(xml_again) == doc
    assert dump_yaml(load_xml(xml_again)) == yaml_text
    assert dump_xml(load_yaml(yaml_text)) == xml_again


def test_demo_xml_and_demo_yaml_hold_the_same_tree():
    assert load_tree(DATA / "demo.xml") == load_tree(DATA / "demo.yaml")


def test_yaml_scalars_are_kept_as_xml_would_hold_them():
    doc = load_yaml("trees:\n  M:\n    root:\n      Lift: {height: 0.50, verbose: yes, a: 1e3, b: -7, c: 'x y'}\n")
    assert doc.trees["M"].root.params == {"height": "0.50", "verbose": "true", "a": "1e3", "b": "-7", "c": "x y"}


def test_yaml_short_forms_bare_id_and_child_list():
    doc = load_yaml(
        "trees:\n  M:\n    root:\n      Sequence:\n        - AlwaysSuccess\n        - Inverter:\n"
        "          - AlwaysFailure\n        - LookAround:\n"
    )
    assert doc.trees["M"].root == NodeModel(
        "Sequence",
        children=[
            NodeModel("AlwaysSuccess"),
            NodeModel("Inverter", children=[NodeModel("AlwaysFailure")]),
            NodeModel("LookAround"),
        ],
    )


def test_dump_yaml_quotes_strings_that_yaml_would_read_otherwise():
    doc = TreeDocument(
        trees={
            "M": TreeDefinition(
                "M",
                NodeModel(
                    "X",
                    params={
                        "a": "yes",
                        "b": "",
                        "c": "null",
                        "d": "{k}",
                        "e": "@x",
                        "f": "a: b",
                        "g": " pad",
                        "h": "True",
                    },
                ),
            )
        }
    )
    assert load_yaml(dump_yaml(doc)) == doc


def test_dump_xml_with_catalog_writes_tree_nodes_model_of_non_builtin_nodes_used():
    text = dump_xml(load_tree(DATA / "demo.xml"), fake_catalog())
    assert '<Action ID="Explore">' in text
    assert (
        '<input_port name="min_score" type="float" default="0.5">lowest detection score accepted</input_port>' in text
    )
    assert '<output_port name="target_pose" type="Pose2D">where the object was seen</output_port>' in text
    assert '<Control ID="RecoveryNode">' in text
    assert 'ID="Sequence"' not in text and 'ID="Timeout"' not in text  # BT.CPP built-ins need no model
    assert load_xml(text) == load_tree(DATA / "demo.xml")


def test_billion_laughs_is_refused_with_one_line():
    with pytest.raises(TreeFileError) as info:
        load_tree(DATA / "billion_laughs.xml")
    assert str(info.value) == (
        f"{DATA / 'billion_laughs.xml'}:3:2: XML entity declarations are refused "
        "(EntitiesForbidden: 'lol'); remove the <!DOCTYPE>/<!ENTITY> block; "
        "tree files need no entities"
    )


def test_external_entity_is_refused():
    text = '<?xml version="1.0"?>\n<!DOCTYPE r [<!ENTITY x SYSTEM "file:///etc/passwd">]>\n<root>&x;</root>'
    with pytest.raises(TreeFileError, match=r"^e\.xml:2:14: XML entity declarations are refused"):
        load_xml(text, source="e.xml")


def test_yaml_python_tag_is_refused():
    with pytest.raises(TreeFileError) as info:
        load_tree(DATA / "python_tag.yaml")
    assert str(info.value) == (
        f"{DATA / 'python_tag.yaml'}:5:31: YAML tag '!!python/object/apply:os.system' "
        "is refused; tree files hold plain mappings and lists only"
    )
    with pytest.raises(TreeFileError, match=r"^t\.yaml:1:8: YAML tag '!!python/name:os.system' is refused"):
        load_yaml("trees: !!python/name:os.system\n", source="t.yaml")


def test_yaml_alias_is_refused():
    text = "trees:\n  M:\n    root:\n      Sequence: [&x Explore: {target_label: a}, *x]\n"
    with pytest.raises(TreeFileError, match=r"^t\.yaml:4:49: YAML alias '\*x' is refused"):
        load_yaml(text, source="t.yaml")


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            '<root BTCPP_format="4">\n  <BehaviorTree ID="M">\n    <Sequence>\n  </BehaviorTree>\n</root>',
            "t.xml:4:5: malformed XML: mismatched tag; fix the XML syntax there",
        ),
        (
            '<BehaviorTree ID="M"/>',
            "t.xml:1:1: the top element is <BehaviorTree>, not <root>; a BehaviorTree.CPP v4 file starts with "
            '<root BTCPP_format="4">',
        ),
        (
            '<root BTCPP_format="3"/>',
            't.xml:1:7: BTCPP_format="3" is not supported; capermoma_bt reads version 4; convert the file to v4 '
            "(Groot2 does this when it opens and saves it)",
        ),
        (
            '<root>\n <BehaviorTree ID="M">\n  <Action name="x"/></BehaviorTree></root>',
            't.xml:3:3: <Action> has no ID; write <Action ID="NodeType" .../> or simply <NodeType .../>',
        ),
        ("<root>\n  <include/></root>", 't.xml:2:3: <include> has no path; write <include path="other_trees.xml"/>'),
        (
            '<root>\n  <include ros_pkg="nav2" path="x.xml"/></root>',
            "t.xml:2:12: <include ros_pkg=...> needs ROS to find the package; write the file's path relative to this file",
        ),
        ("", "t.xml:1:1: malformed XML: no element found; fix the XML syntax there"),
    ],
)
def test_xml_structure_errors_are_one_line_with_place(text, message):
    with pytest.raises(TreeFileError) as info:
        load_xml(text, source="t.xml")
    assert str(info.value) == message


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            "trees:\n  Main:\n    root:\n      Explore: {target_label: x\n",
            "t.yaml:5:1: malformed YAML: while parsing a flow mapping did not find expected ',' or '}'; "
            "fix the YAML syntax there",
        ),
        (
            "trees:\n  Main:\n    root:\n      Explore: {target_label: {target}}\n",
            "t.yaml:4:31: 'target_label' of 'Explore' is a mapping, not a value; quote blackboard references: "
            'write "{target}" (YAML reads {target} as a mapping)',
        ),
        (
            "trees:\n  M:\n    root:\n      Explore: {target_label: x, target_label: y}\n",
            "t.yaml:4:34: 'target_label' appears twice in node 'Explore' (first at t.yaml:4:17); keep one of them",
        ),
        (
            "trees:\n  M:\n    root:\n      Sequence:\n        - Explore:\n          target_label: x\n",
            "t.yaml:5:11: a node is a one-key mapping (node ID -> attributes), found 2 keys: Explore, target_label; "
            "indent the attributes target_label under 'Explore:'",
        ),
        (
            "main_tre: Main\ntrees: {}\n",
            "t.yaml:1:1: unknown key 'main_tre' in the file; did you mean 'main_tree'? the file takes: main_tree, include, "
            "trees, node_models",
        ),
        (
            "trees:\n  M:\n    rot: AlwaysSuccess\n",
            "t.yaml:3:5: unknown key 'rot' in tree 'M'; did you mean 'root'? tree 'M' takes: root, ports",
        ),
        (
            "trees:\n  M:\n    root:\n      - AlwaysSuccess\n",
            "t.yaml:4:7: a list where one node belongs; a tree's root is one node: wrap the list in a control node, "
            "e.g. Sequence: [...]",
        ),
        (
            "trees:\n  M:\n    ports: {t: {direction: sideways}}\n    root: AlwaysSuccess\n",
            "t.yaml:3:28: port 't' has direction 'sideways'; use one of input, output, inout",
        ),
        ("", "t.yaml:1:1: the file is empty; a tree file has main_tree: and trees: (see docs/tree-files.md)"),
    ],
)
def test_yaml_structure_errors_are_one_line_with_place(text, message):
    with pytest.raises(TreeFileError) as info:
        load_yaml(text, source="t.yaml")
    assert str(info.value) == message


def test_duplicate_tree_id_is_raised_strictly_and_recorded_leniently():
    path = DATA / "duplicate_tree.xml"
    with pytest.raises(ValidationError) as info:
        load_tree(path)
    assert info.value.errors == [
        f"{path}:8:3: BehaviorTree ID 'Grasp' is defined twice (first defined at "
        f"{path}:5:3); rename one of them; IDs must be unique within a file"
    ]
    doc = load_tree(path, strict=False)
    assert doc.trees["Grasp"].root == NodeModel("AlwaysSuccess")  # the first one is kept
    assert [str(p) for p in doc.problems] == info.value.errors


def test_duplicate_tree_id_in_yaml():
    text = "main_tree: Main\ntrees:\n  Main:\n    root: AlwaysSuccess\n  Main:\n    root: AlwaysFailure\n"
    with pytest.raises(
        ValidationError,
        match=r"^d\.yaml:5:3: BehaviorTree ID 'Main' is defined twice "
        r"\(first defined at d\.yaml:3:3\)",
    ):
        load_yaml(text, source="d.yaml")


def test_several_roots_in_one_behavior_tree():
    text = '<root>\n  <BehaviorTree ID="M">\n    <AlwaysSuccess/>\n    <AlwaysFailure/></BehaviorTree></root>'
    with pytest.raises(ValidationError) as info:
        load_xml(text, source="r.xml")
    assert info.value.errors == [
        "r.xml:4:5: BehaviorTree 'M' has 2 root nodes; a BehaviorTree holds exactly "
        "one; wrap them in a Sequence (or another control node)"
    ]


def test_load_tree_file_errors_name_the_file(tmp_path: Path):
    with pytest.raises(UserError, match=r"^.*nope\.xml: no such file; check the path$"):
        load_tree(tmp_path / "nope.xml")
    with pytest.raises(UserError, match=r"unknown tree file extension '\.txt'; name it \.xml"):
        load_tree(tmp_path / "tree.txt")
    folder = tmp_path / "dir.yaml"
    folder.mkdir()
    with pytest.raises(UserError, match="is a directory, not a tree file"):
        load_tree(folder)
    latin = tmp_path / "latin.xml"
    latin.write_bytes(b'<root>\n  <BehaviorTree ID="caf\xe9"/></root>')
    with pytest.raises(UserError, match=r"latin\.xml:2:24: byte 0xe9 is not UTF-8 text; save the file as UTF-8"):
        load_tree(latin)


def test_convert_both_ways_and_never_overwrite_source(tmp_path: Path):
    yaml_path, xml_path = tmp_path / "demo.yaml", tmp_path / "demo.xml"
    doc = convert(DATA / "demo.xml", yaml_path)
    assert load_tree(yaml_path) == doc
    convert(yaml_path, xml_path)
    assert load_tree(xml_path) == doc
    assert xml_path.read_text() == dump_xml(doc, None)
    with pytest.raises(UserError, match="is the file being converted"):
        convert(xml_path, xml_path)
    assert load_tree(xml_path) == doc
    with pytest.raises(UserError, match="unknown tree file extension"):
        convert(xml_path, tmp_path / "out.json")
    assert not (tmp_path / "out.json").exists()


def test_convert_of_a_broken_file_leaves_the_target_untouched(tmp_path: Path):
    target = tmp_path / "out.yaml"
    target.write_text("keep me\n")
    broken = tmp_path / "broken.xml"
    broken.write_text("<root><BehaviorTree ID='M'></root>")
    with pytest.raises(TreeFileError):
        convert(broken, target)
    assert target.read_text() == "keep me\n"
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


def test_save_tree_writes_atomically_into_existing_folder_only(tmp_path: Path):
    doc = load_tree(DATA / "demo.yaml")
    save_tree(doc, tmp_path / "t.yml")
    assert load_tree(tmp_path / "t.yml") == doc
    with pytest.raises(UserError, match="does not exist; create it first"):
        save_tree(doc, tmp_path / "missing" / "t.xml")
