"""The manipulation skills' failure paths on the stand-in robot, and one slow end-to-end grasp in PyBullet."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from capermoma_bt.framework.builder import build_tree
from capermoma_bt.framework.registry import load_plugins
from capermoma_bt.framework.runner import run_built
from capermoma_bt.framework.treefile import load_tree
from capermoma_bt.grasping import GraspCandidate
from capermoma_bt.robot.interface import Pose2D
from capermoma_bt.robot.standin import standin_context

from capermoma_bt_manipulation_skills.common import complete_by_symmetry, support_height
from capermoma_bt_manipulation_skills.placement import excluded

ROOT = Path(__file__).resolve().parents[3]


def run(tmp_path: Path, body: str, values: dict, max_sim_time: float = 120.0):
    """Run ``body`` on the stand-in robot with ``values`` on the blackboard; the result and the blackboard."""
    path = tmp_path / "t.xml"
    path.write_text(f'<root BTCPP_format="4" main_tree_to_execute="Main"><BehaviorTree ID="Main">{body}'
                    f'</BehaviorTree></root>')
    context, robot = standin_context(seed=0)
    context.params.update({"target_label": "apple", "detector": "oracle"})
    plugins = load_plugins()
    # the values are seeded below, which the validator cannot know of
    built = build_tree(load_tree(path), plugins.catalog(), plugins.skill_classes(), context, validate=False)
    for key, value in values.items():
        built.blackboard.set("/" + key, value, record=False)
    result = run_built(built, robot, max_sim_time=max_sim_time)
    return result, built.blackboard


def top_grasp(center, score: float = 1.0) -> GraspCandidate:
    """A grasp from above at ``center`` (palm 4.5 cm above it, closing along map y)."""
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2] = [-1, 0, 0], [0, 1, 0], [0, 0, -1]
    pose[:3, 3] = np.asarray(center, float) + [0, 0, 0.045]
    return GraspCandidate(pose, 0.08, score, pose[:3, 2].copy(), 1.0, {"center_depth": 0.045})


def test_empty_cloud_fails_with_empty_cloud(tmp_path):
    cloud = (np.zeros((5, 3)), np.zeros((5, 3)))
    result, _ = run(tmp_path, '<SynthesizeGrasps target_cloud="{tc}" grasps="{g}"/>', {"tc": cloud})
    assert result.outcome == "FAILURE"
    assert result.failures[0]["reason"].startswith("empty_cloud: the target's map has 5 points")


def test_no_grasps_fails_placement(tmp_path):
    result, _ = run(tmp_path, '<PlanBasePlacement grasps="{g}" base_goal="{b}" grasp="{x}"/>', {"g": []})
    assert result.outcome == "FAILURE" and result.failures[0]["reason"] == "no_grasps: the grasp list is empty"


def test_unreachable_grasp_fails_placement_with_reason(tmp_path):
    # 2.5 m above the floor: no cell of the reachability map is that high
    result, _ = run(tmp_path, '<PlanBasePlacement grasps="{g}" base_goal="{b}" grasp="{x}"/>',
                    {"g": [top_grasp([1.0, 0.0, 2.5])]})
    assert result.outcome == "FAILURE"
    assert result.failures[0]["reason"].startswith("no_placement: no_reachable_base_pose")


def test_reachable_grasp_gets_a_base_pose_within_reach(tmp_path):
    target = np.array([1.0, 0.5, 0.6])
    result, bb = run(tmp_path, '<PlanBasePlacement grasps="{g}" base_goal="{b}" grasp="{x}" grasp_index="{i}"/>',
                     {"g": [top_grasp(target)]})
    assert result.outcome == "SUCCESS"
    base = bb.get("/b")
    assert 0.25 <= np.hypot(base.x - target[0], base.y - target[1]) <= 1.0
    assert bb.get("/i") == 0


def test_grasp_out_of_reach_fails_with_ik_failed(tmp_path):
    # 3 m in front of a base that may move 5 cm: no IK
    result, bb = run(tmp_path, '<GraspObject grasp="{g}" base_motion="0.05" failure="{f}"/>',
                     {"g": top_grasp([3.0, 0.0, 0.6])})
    assert result.outcome == "FAILURE"
    assert bb.get("/f") == "ik_failed"
    assert result.failures[-1]["reason"].startswith("ik_failed: no pre-grasp IK")


def test_failures_exclude_grasps_and_base_poses():
    base = Pose2D(1.0, 2.0, 0.0)
    drop, bases = excluded([{"reason": "missed", "grasp_index": 3, "base": base},
                            {"reason": "ik_failed", "grasp_index": 1, "base": base},
                            {"reason": "collision", "grasp_index": 2, "base": base},
                            {"reason": "plan_failed", "grasp_index": 2, "base": Pose2D(0.0, 0.0, 0.0)}])
    assert drop == {3, 2}  # missed once, or its placement failed twice
    assert [g for g, _ in bases] == [1, 2, 2]


def test_failure_is_branches_on_the_reason(tmp_path):
    body = '<FailureIs failure="{f}" one_of="missed, slipped"/>'
    assert run(tmp_path, body, {"f": "slipped"})[0].outcome == "SUCCESS"
    assert run(tmp_path, body, {"f": "ik_failed"})[0].outcome == "FAILURE"


def test_note_and_clear_failures(tmp_path):
    body = ('<Sequence><NoteGraspFailure failure="{f}" grasp_index="{i}" failures="{fl}"/>'
            '<NoteGraspFailure failure="{f}" grasp_index="{i}" failures="{fl}"/></Sequence>')
    result, bb = run(tmp_path, body, {"f": "missed", "i": 4})
    assert result.outcome == "SUCCESS"
    assert [e["grasp_index"] for e in bb.get("/fl")] == [4, 4]
    result, bb = run(tmp_path, '<ClearGraspFailures failures="{fl}"/>', {"fl": [{"grasp_index": 1}]})
    assert bb.get("/fl") == []


def test_symmetry_completion_recovers_a_spheres_centre():
    rng = np.random.default_rng(0)
    d = rng.normal(size=(2000, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    d = d[d[:, 0] < 0.0]                      # the half seen from -x
    pts = np.array([2.0, 1.0, 0.5]) + 0.04 * d
    full, normals = complete_by_symmetry(pts, d, viewpoint_xy=(0.0, 1.0), percentile=100.0)
    assert len(full) == 2 * len(pts)
    assert np.allclose(full.mean(axis=0), [2.0, 1.0, 0.5], atol=0.002)
    assert np.allclose(np.linalg.norm(normals, axis=1), 1.0)


def test_support_height_from_the_table_under_the_object():
    table = np.column_stack([np.random.default_rng(1).uniform(0.8, 1.2, (400, 2)), np.full(400, 0.5)])
    obj = np.array([[1.0, 1.0, 0.52], [1.0, 1.0, 0.58], [1.02, 1.0, 0.55]])
    assert support_height(obj, table) == pytest.approx(0.5)
    assert support_height(obj, np.zeros((0, 3))) == pytest.approx(0.51)


@pytest.mark.slow
def test_grasps_the_apple_in_scenario1_pose0():
    from capermoma_bt.framework.context import SkillContext
    from capermoma_bt.framework.runner import run_tree
    from capermoma_bt.sim.session import open_session

    with open_session("scenario1", pose=0, seed=0, camera_size=(320, 240)) as s:
        ctx = SkillContext(robot=s.robot, clock=s, rng=np.random.default_rng(0), world=s.world,
                           params={"target_label": s.world.target_label, "detector": "oracle"})
        result = run_tree(load_tree(ROOT / "trees" / "grasp_only.xml"), ctx, s, viz="none", max_sim_time=240)
        assert result.outcome == "SUCCESS"
        assert s.world.ground_truth.lifted()
        assert s.world.ground_truth.base_table_contacts() == 0
