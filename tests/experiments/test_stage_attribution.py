"""Stage attribution reads the stage each skill declares (the catalogue's ``stage``), no node IDs in code."""

from __future__ import annotations

from capermoma_bt.experiments.judge import stage_of_skills
from capermoma_bt.framework.builder import build_tree
from capermoma_bt.framework.registry import load_plugins
from capermoma_bt.framework.xml_io import load_xml
from capermoma_bt.testing import standin_context


def test_stages_come_from_the_skills_declarations_in_the_catalogue():
    plugins = load_plugins()
    catalog = plugins.catalog()
    assert (catalog["MoveBase"].stage, catalog["OpenGripper"].stage, catalog["Wait"].stage) == (
        "navigation",
        "grasp",
        None,
    )
    doc = load_xml(
        '<root BTCPP_format="4"><BehaviorTree ID="M"><Sequence>'
        '<MoveBase x="0.1" y="0"/><OpenGripper/><Wait seconds="0.1"/><AlwaysSuccess/>'
        "</Sequence></BehaviorTree></root>"
    )
    context, _ = standin_context(seed=0)
    built = build_tree(doc, catalog, plugins.skill_classes(), context)
    assert stage_of_skills(built) == {"MoveBase": "navigation", "OpenGripper": "grasp"}
    assert catalog["MoveBase"].to_dict()["stage"] == "navigation"
