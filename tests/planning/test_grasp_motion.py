"""The grasp, put-down and carry motions planned alone: kinematics, a checker and a seeded generator."""

from __future__ import annotations

import numpy as np
import pytest

from capermoma_bt.grasping import GraspCandidate
from capermoma_bt.planning.grasp_motion import (
    GraspMotion,
    MotionFailure,
    PlaceMotion,
    plan_carry_fold,
    plan_grasp_motion,
    plan_place_motion,
)
from capermoma_bt.planning.kinematics import HsrKinematics
from capermoma_bt.planning.postures import carry_posture
from capermoma_bt.robot.interface import Pose2D

Q0 = {
    "odom_x_joint": 0.0,
    "odom_y_joint": 0.0,
    "odom_t_joint": 0.0,
    "torso_lift_joint": 0.0,
    "arm_lift_joint": 0.0,
    "arm_flex_joint": 0.0,
    "arm_roll_joint": -1.57,
    "wrist_flex_joint": -1.57,
    "wrist_roll_joint": 0.0,
    "head_pan_joint": 0.0,
    "head_tilt_joint": 0.0,
}
BASE = Pose2D(0.0, 0.0, 0.0)


def top_grasp(center) -> GraspCandidate:
    """A grasp from above at ``center`` (palm 4.5 cm above it, closing along map y)."""
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2] = [-1, 0, 0], [0, 1, 0], [0, 0, -1]
    pose[:3, 3] = np.asarray(center, float) + [0, 0, 0.045]
    return GraspCandidate(pose, 0.08, 1.0, pose[:3, 2].copy(), 1.0, {"center_depth": 0.045})


def free(q) -> bool:
    return True


def test_a_reachable_grasp_gets_a_path_and_a_straight_approach_ending_at_the_grasp(kin: HsrKinematics) -> None:
    grasp = top_grasp([0.6, 0.1, 0.5])
    motion = plan_grasp_motion(kin, Q0, BASE, grasp, free, np.random.default_rng(0), pregrasp_distance=0.10)
    assert isinstance(motion, GraspMotion), motion
    end = kin.fk(motion.approach[-1], "hand_palm_link")
    assert np.linalg.norm(end[:3, 3] - motion.grasp.pose[:3, 3]) < 0.01
    start = kin.fk(motion.path[-1], "hand_palm_link")
    assert np.linalg.norm(start[:3, 3] - motion.grasp.pregrasp_pose(0.10)[:3, 3]) < 0.01
    arm = ("arm_lift_joint", "arm_flex_joint", "arm_roll_joint", "wrist_flex_joint", "wrist_roll_joint")
    assert np.allclose([motion.path[-1][n] for n in arm], [motion.approach[0][n] for n in arm], atol=1e-6)


def test_the_same_seed_plans_the_same_motion(kin: HsrKinematics) -> None:
    grasp = top_grasp([0.6, 0.1, 0.5])
    a = plan_grasp_motion(kin, Q0, BASE, grasp, free, np.random.default_rng(5))
    b = plan_grasp_motion(kin, Q0, BASE, grasp, free, np.random.default_rng(5))
    assert isinstance(a, GraspMotion) and isinstance(b, GraspMotion)
    assert a.path == b.path and a.approach == b.approach


def test_failures_report_the_most_advanced_cause(kin: HsrKinematics) -> None:
    far = plan_grasp_motion(kin, Q0, BASE, top_grasp([3.0, 0.0, 0.6]), free, np.random.default_rng(0), base_motion=0.05)
    assert isinstance(far, MotionFailure) and far.reason == "ik_failed"
    assert far.detail.startswith("no pre-grasp IK")
    blocked = plan_grasp_motion(kin, Q0, BASE, top_grasp([0.6, 0.1, 0.5]), lambda q: False, np.random.default_rng(0))
    assert isinstance(blocked, MotionFailure) and blocked.reason == "collision"
    assert "the pre-grasp configuration collides" in blocked.detail


def test_a_put_down_goes_straight_down_to_the_place_pose(kin: HsrKinematics) -> None:
    palm = top_grasp([0.6, 0.0, 0.5]).pose
    motion = plan_place_motion(kin, Q0, BASE, palm, free, np.random.default_rng(0), preplace_height=0.06)
    assert isinstance(motion, PlaceMotion), motion
    heights = [kin.fk(q, "hand_palm_link")[2, 3] for q in motion.descend]
    assert heights[0] == pytest.approx(palm[2, 3] + 0.06, abs=0.01) and heights[-1] == pytest.approx(
        palm[2, 3], abs=0.01
    )
    assert all(a >= b - 1e-6 for a, b in zip(heights, heights[1:], strict=False))
    out = plan_place_motion(kin, Q0, BASE, top_grasp([3.0, 0.0, 0.5]).pose, free, np.random.default_rng(0))
    assert isinstance(out, MotionFailure) and (out.reason, out.detail) == ("place_motion", "no pre-place IK")


def test_the_carry_fold_ends_in_the_carry_posture(kin: HsrKinematics) -> None:
    q = {**Q0, "arm_flex_joint": -1.0, "wrist_flex_joint": -0.5, "arm_lift_joint": 0.2}
    path = plan_carry_fold(kin, q, free, np.random.default_rng(0))
    assert path is not None
    goal = carry_posture(kin, q, 0.0)
    assert all(path[-1][n] == pytest.approx(goal[n], abs=1e-6) for n in ("arm_lift_joint", "wrist_roll_joint"))
    assert plan_carry_fold(kin, q, lambda q: False, np.random.default_rng(0)) is None
