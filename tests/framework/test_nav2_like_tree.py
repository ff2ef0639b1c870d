"""Nav2's kind of tree (our own fixture with the node kinds and structure of Nav2's
navigate_to_pose_w_replanning_and_recovery.xml) loads and ticks to SUCCESS on the stand-in robot,
with a stub plugin of Nav2's node names (controls and decorators included)."""

from __future__ import annotations

import math

import nav2_stub
import pytest
from tree_test_catalog import DATA

from capermoma_bt.framework import registry
from capermoma_bt.framework.runner import run_tree
from capermoma_bt.framework.treefile import load_tree
from capermoma_bt.framework.validate import validate
from capermoma_bt.testing import standin_context


def nav2_plugins(prefer: str = "Wait=nav2-stub"):
    """The installed plugins plus the stub; Nav2's Wait clashes with the core plugin's, so prefer one."""
    pm = registry.plugin_manager()
    pm.register(nav2_stub, name="nav2-stub")
    return registry.load_plugins(pm, prefer=prefer)


def test_the_wait_clash_is_reported_and_settled_by_a_preference_or_a_qualified_id():
    doc = load_tree(DATA / "nav2_like_navigate.xml")
    with pytest.warns(registry.PluginLoadWarning, match="'Wait' is claimed by two distributions"):
        catalog = nav2_plugins(prefer="").catalog()
    problems = [d.message for d in validate(doc, catalog, external_values={"goal": "1;1;0"})]
    assert problems == ["node 'Wait' is provided by two distributions (capermoma-bt-core-skills 0.1.0 and nav2-stub)"]
    assert catalog["nav2-stub:Wait"].ports["wait_duration"].default == 1.0
    assert "seconds" in catalog["capermoma-bt-core-skills:Wait"].ports


def test_the_nav2_like_tree_is_sound_with_the_stub_plugin():
    doc = load_tree(DATA / "nav2_like_navigate.xml")
    catalog = nav2_plugins().catalog()
    assert validate(doc, catalog, external_values={"goal": "1.2;0.6;0.0"}) == []
    kinds = {catalog[n.id].kind for t in doc.trees.values() for n in t.root.walk()}
    assert kinds == {"Control", "Decorator", "Action", "Condition"}
    assert catalog["PipelineSequence"].kind == "Control" and catalog["RateController"].kind == "Decorator"


def test_it_ticks_to_success_on_the_standin_robot_through_a_recovery():
    doc = load_tree(DATA / "nav2_like_navigate.xml")
    context, robot = standin_context(seed=0)
    result = run_tree(
        doc, context, robot, plugins=nav2_plugins(), viz="none", max_sim_time=60.0, external={"goal": "1.2;0.6;0.0"}
    )
    assert result.outcome == "SUCCESS"
    pose = robot.base_pose()
    assert math.hypot(pose.x - 1.2, pose.y - 0.6) < 0.05
    # FollowPath failed once (fail_times="1"), its RecoveryNode cleared the costmap and drove again
    assert [f["reason"] for f in result.failures] == ["stub: no progress"]


def test_qualified_ids_pick_one_distribution_without_a_preference(tmp_path):
    text = (
        '<root BTCPP_format="4"><BehaviorTree ID="M"><Sequence>'
        '<nav2-stub:Wait wait_duration="0.2"/>'
        '<Action ID="capermoma-bt-core-skills:Wait" seconds="0.2"/>'
        "</Sequence></BehaviorTree></root>"
    )
    path = tmp_path / "q.xml"
    path.write_text(text)
    with pytest.warns(registry.PluginLoadWarning):
        plugins = nav2_plugins(prefer="")
    context, robot = standin_context(seed=0)
    result = run_tree(load_tree(path), context, robot, plugins=plugins, viz="none", max_sim_time=5.0)
    assert result.outcome == "SUCCESS" and 0.35 <= result.sim_time <= 0.6
