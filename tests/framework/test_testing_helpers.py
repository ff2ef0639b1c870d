"""capermoma_bt.testing: the helpers tests of trees and skills share."""

from __future__ import annotations

from runtime_helpers import TEST_SKILLS

from capermoma_bt.framework.control_specs import CONTROL_NODE_IDS
from capermoma_bt.testing import catalog_with, load_tree_text, run_snippet, standin_context, tree_xml


def test_run_snippet_runs_the_given_skills_on_the_standin(tmp_path):
    body = '<Sequence><Emit value="2.5" out="{v}"/><Expect value="{v}" equals="2.5"/></Sequence>'
    result, robot = run_snippet(tmp_path, body, skills=TEST_SKILLS)
    assert result.outcome == "SUCCESS"
    assert robot.now() == result.sim_time
    body = '<Sequence><Emit value="2.5" out="{v}"/><Expect value="{v}" equals="3"/></Sequence>'
    result, _ = run_snippet(tmp_path, body, skills=TEST_SKILLS)
    assert result.outcome == "FAILURE"
    assert [f["reason"] for f in result.failures] == ["got 2.5"]


def test_run_snippet_takes_the_installed_plugins_by_default(tmp_path):
    result, robot = run_snippet(tmp_path, '<MoveBase x="0.3" y="0" theta="0"/>', max_sim_time=20)
    assert result.outcome == "SUCCESS"
    assert abs(robot.base_pose().x - 0.3) < 0.05


def test_catalog_with_holds_the_builtin_nodes_and_the_skills():
    catalog = catalog_with(TEST_SKILLS)
    assert set(CONTROL_NODE_IDS) | set(TEST_SKILLS) == set(catalog)
    assert catalog["Emit"].distribution == "tests"
    assert catalog["Emit"].ports["value"].default == 1.5


def test_tree_text_and_context(tmp_path):
    assert tree_xml("<AlwaysSuccess/>", wrap=True, main="T") == (
        '<root BTCPP_format="4" main_tree_to_execute="T"><BehaviorTree ID="T"><AlwaysSuccess/></BehaviorTree></root>'
    )
    doc = load_tree_text(tmp_path, "<AlwaysSuccess/>", wrap=True)
    assert list(doc.trees) == ["Main"]
    context, robot = standin_context(seed=3)
    assert context.robot is robot and context.clock is robot and context.params == {"seed": 3}
    assert context.rng.integers(1000) == standin_context(seed=3)[0].rng.integers(1000)
