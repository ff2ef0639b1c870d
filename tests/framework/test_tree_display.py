"""Showing trees (text, JSON, DOT, pictures), the Groot2 export, and the `capermoma tree` commands."""

from __future__ import annotations

import json
from pathlib import Path

import defusedxml.ElementTree as SafeET
import pytest
from tree_test_catalog import DATA, fake_catalog

from capermoma_bt.app import cli_tree
from capermoma_bt.cli import main
from capermoma_bt.framework.display import render_text, to_dot, to_json, write_graph
from capermoma_bt.framework.groot import tree_nodes_model_xml
from capermoma_bt.framework.treefile import load_tree


@pytest.fixture()
def demo():
    return load_tree(DATA / "demo.xml")


def test_render_text_expands_and_marks_subtrees(demo):
    text = render_text(demo, fake_catalog())
    lines = text.splitlines()
    assert lines[0] == "Fetch  (main tree)"
    assert lines[1] == '└─ Sequence "fetch"'
    assert "   ├─ SetBlackboard  value=apple output_key={target}" in lines
    assert '   │  └─ SubTree ⇒ ApproachAndGrasp "grasp"  pose={object_pose}' in lines
    assert "   │     └─ RecoveryNode  number_of_retries=2" in lines
    assert "   │        │  ├─ Approach  goal={pose} tolerance={tolerance}" in lines
    assert lines[-1] == "         └─ Lift  height=0.08"
    assert "not installed" not in text


def test_render_text_marks_unknown_recursive_and_unused():
    doc = load_tree(DATA / "bad_pick.xml", strict=False)
    text = render_text(doc, fake_catalog())
    assert "├─ Explor  target_label=apple  [not installed]" in text
    assert "SubTree ⇒ Graps  [unknown tree]" in text
    assert "SubTree ⇒ Loop  [recursive: not expanded]" in text
    assert "\nEmpty  (not included by the main tree)\n└─ (empty)\n" in text


def test_to_json_is_the_model(demo):
    data = json.loads(to_json(demo))
    assert data == demo.to_dict()
    assert data["main_tree"] == "Fetch"
    assert data["trees"][1]["ports"][1] == {
        "name": "tolerance",
        "direction": "input",
        "default": "0.05",
        "description": "how close the base must get, in metres",
    }


def test_to_dot_has_nodes_edges_and_subtree_cluster(demo):
    dot = to_dot(demo, fake_catalog())
    assert dot.startswith('digraph "Fetch" {')
    assert 'n1 [label="Sequence\\n\\"fetch\\"", shape=box, fillcolor="#d6e6f5"];' in dot
    assert 'n5 [label="IsDetected\\nlabel={target}", shape=ellipse, fillcolor="#fbefc4"];' in dot
    assert "subgraph cluster_11 {" in dot and 'label="SubTree ApproachAndGrasp"; style=dashed;' in dot
    assert "  n10 -> n11;" in dot and "  n11 -> n12;" in dot
    assert dot.count(" -> ") == 19  # 20 shown nodes in one connected tree
    assert dot.rstrip().endswith("}")


@pytest.mark.parametrize("suffix", [".png", ".svg", ".dot"])
def test_write_graph(tmp_path: Path, demo, suffix):
    out = tmp_path / f"tree{suffix}"
    write_graph(demo, out, fake_catalog())
    data = out.read_bytes()
    if suffix == ".png":
        assert data[:8] == b"\x89PNG\r\n\x1a\n"
    elif suffix == ".svg":
        assert b"<svg" in data[:1000] and b"ApproachAndGrasp" in data
    else:
        assert data.startswith(b'digraph "Fetch"')
    assert sorted(p.name for p in tmp_path.iterdir()) == [out.name]


def test_write_graph_refuses_unknown_format(tmp_path: Path, demo):
    from capermoma_bt.errors import UserError

    with pytest.raises(UserError, match=r"cannot draw a '\.jpg' file; name it \.svg, \.png, \.pdf or \.dot"):
        write_graph(demo, tmp_path / "x.jpg")


def test_groot_export_parses_and_lists_ports():
    text = tree_nodes_model_xml(fake_catalog())
    root = SafeET.fromstring(text.encode())
    assert root.tag == "root" and root.get("BTCPP_format") == "4"
    entries = {e.get("ID"): e for e in root.find("TreeNodesModel")}
    assert sorted(entries) == [
        "Approach",
        "Explore",
        "GraspObject",
        "IsDetected",
        "Lift",
        "LookAround",
        "RecoveryNode",
        "UtilitySelector",
    ]
    assert entries["IsDetected"].tag == "Condition" and entries["RecoveryNode"].tag == "Control"
    ports = [(p.tag, p.get("name"), p.get("type"), p.get("default"), p.text) for p in entries["Explore"]]
    assert ports == [
        ("input_port", "target_label", "str", None, "object class to look for"),
        ("input_port", "min_score", "float", "0.5", "lowest detection score accepted"),
        ("output_port", "target_pose", "Pose2D", None, "where the object was seen"),
    ]
    assert entries["Lift"][1].get("default") == "false"


# ----------------------------------------------------------------------------------------- the CLI


@pytest.fixture()
def cli_catalog(monkeypatch):
    monkeypatch.setattr(cli_tree, "_catalog", fake_catalog)


def test_cli_validate_sound_and_unsound(cli_catalog, capsys):
    assert main(["tree", "validate", str(DATA / "demo.yaml")]) == 0
    assert capsys.readouterr().out == f"{DATA / 'demo.yaml'}: sound (2 trees, 20 nodes)\n"
    assert main(["tree", "validate", str(DATA / "bad_dataflow.yaml")]) == 2
    captured = capsys.readouterr()
    assert len(captured.out.splitlines()) == 4
    assert captured.out.splitlines()[0].startswith(f"{DATA / 'bad_dataflow.yaml'}:7:21: Explore reads {{target}}")
    assert captured.err == f"{DATA / 'bad_dataflow.yaml'}: 4 problems; the tree is not sound\n"


def test_cli_validate_json_and_parse_errors(cli_catalog, capsys):
    assert main(["tree", "validate", "--json", str(DATA / "billion_laughs.xml")]) == 2
    result = json.loads(capsys.readouterr().out)
    assert result["ok"] is False
    assert result["diagnostics"] == [
        {
            "file": str(DATA / "billion_laughs.xml"),
            "line": 3,
            "column": 2,
            "message": "XML entity declarations are refused (EntitiesForbidden: 'lol')",
            "hint": "remove the <!DOCTYPE>/<!ENTITY> block; tree files need no entities",
        }
    ]
    assert main(["tree", "validate", str(DATA / "duplicate_tree.xml")]) == 2
    assert "BehaviorTree ID 'Grasp' is defined twice" in capsys.readouterr().out
    assert main(["tree", "validate", "--external-key", "target", str(DATA / "demo.xml")]) == 0


def test_cli_convert_show_and_export(cli_catalog, capsys, tmp_path: Path):
    out_yaml, out_xml = tmp_path / "d.yaml", tmp_path / "d.xml"
    assert main(["tree", "convert", str(DATA / "demo.xml"), str(out_yaml)]) == 0
    assert main(["tree", "convert", str(out_yaml), str(out_xml)]) == 0
    assert load_tree(out_xml) == load_tree(DATA / "demo.xml") == load_tree(out_yaml)
    capsys.readouterr()
    assert main(["tree", "show", str(out_yaml)]) == 0
    assert capsys.readouterr().out.startswith("Fetch  (main tree)\n")
    assert main(["tree", "show", "--json", str(out_yaml)]) == 0
    assert json.loads(capsys.readouterr().out)["main_tree"] == "Fetch"
    assert main(["tree", "show", str(out_yaml), "--dot", str(tmp_path / "g.svg")]) == 0
    assert (tmp_path / "g.svg").read_bytes().lstrip().startswith(b"<?xml")
    assert main(["tree", "export-groot", str(tmp_path / "groot.xml")]) == 0
    assert "wrote" in capsys.readouterr().out
    assert SafeET.parse(tmp_path / "groot.xml").getroot().find("TreeNodesModel") is not None


def test_cli_bad_input_is_one_line_and_exit_2(cli_catalog, capsys, tmp_path: Path):
    assert main(["tree", "show", str(tmp_path / "missing.xml")]) == 2
    assert capsys.readouterr().err == f"capermoma: error: {tmp_path / 'missing.xml'}: no such file; check the path\n"
    assert main(["tree", "convert", str(DATA / "demo.xml"), str(tmp_path / "x.json")]) == 2
    assert "unknown tree file extension '.json'" in capsys.readouterr().err
    assert main(["tree", "export-groot", str(tmp_path / "groot.txt")]) == 2


def test_catalog_falls_back_to_control_nodes_without_registry():
    catalog = cli_tree._catalog()
    assert "Sequence" in catalog and "RecoveryNode" in catalog
