"""HsrKinematics: FK against the model's reference poses, mimic, Jacobian, limits."""

from __future__ import annotations

import math

import numpy as np
import pytest

from capermoma_bt.planning.kinematics import HsrKinematics
from capermoma_bt.robot import hsrb_model
from capermoma_bt.robot.interface import Pose2D


def test_joint_names_and_limits(kin: HsrKinematics) -> None:
    assert set(kin.joint_names) == {j.name for j in hsrb_model.JOINTS if j.type != "fixed"}
    for name in kin.joint_names:
        assert kin.limits(name) == pytest.approx(hsrb_model.joint_limits(name))
        assert kin.velocity_limit(name) == pytest.approx(hsrb_model.joint_spec(name).velocity)


@pytest.mark.parametrize(
    "joints, frame, xyz",
    [
        ({}, "hand_palm_link", (0.158, 0.078, 0.8255)),
        ({}, "head_rgbd_sensor_link", (-0.0598, 0.022, 0.9672)),
        ({"arm_flex_joint": -math.pi / 2}, "hand_palm_link", (0.6265, 0.078, 0.323)),
        ({"arm_flex_joint": -math.pi / 2, "wrist_flex_joint": -math.pi / 2}, "hand_palm_link", (0.474, 0.078, 0.1945)),
    ],
)
def test_fk_matches_reference_poses(kin: HsrKinematics, joints: dict, frame: str, xyz: tuple) -> None:
    assert kin.fk(joints, frame)[:3, 3] == pytest.approx(xyz, abs=5e-4)


def test_palm_points_forward_when_arm_is_flexed(kin: HsrKinematics) -> None:
    pose = kin.fk({"arm_flex_joint": -math.pi / 2}, "hand_palm_link")
    assert pose[:3, 2] == pytest.approx([1.0, 0.0, 0.0], abs=1e-9)


def test_mimic_torso_follows_arm_lift(kin: HsrKinematics) -> None:
    q = kin.q_from_dict({"arm_lift_joint": 0.6, "torso_lift_joint": 0.0})
    assert q[kin.index("torso_lift_joint")] == pytest.approx(0.3)
    # the camera rises by half the lift: 1.312 m at full lift (hsrb_facts.md)
    assert kin.fk({"arm_lift_joint": 0.69}, "head_rgbd_sensor_link")[2, 3] == pytest.approx(1.3122, abs=5e-4)
    assert kin.dict_from_q(q)["torso_lift_joint"] == pytest.approx(0.3)


def test_base_joints_move_the_whole_robot(kin: HsrKinematics) -> None:
    base = Pose2D(1.0, -2.0, math.pi / 2)
    local = kin.fk({}, "hand_palm_link")
    moved = kin.fk(kin.base_dict(base), "hand_palm_link")
    assert moved == pytest.approx(base.matrix() @ local, abs=1e-12)


def test_jacobian_matches_finite_differences_with_mimic(kin: HsrKinematics) -> None:
    rng = np.random.default_rng(3)
    for frame in ("hand_palm_link", "head_rgbd_sensor_link"):
        q = kin.clamp(rng.uniform(np.maximum(kin.lower, -2.0), np.minimum(kin.upper, 2.0)))
        joints = list(hsrb_model.BASE_JOINTS + hsrb_model.ARM_JOINTS + hsrb_model.HEAD_JOINTS)
        jac = kin.jacobian(q, frame, joints)
        pose = kin.fk(q, frame)
        eps = 1e-6
        for k, name in enumerate(joints):
            q2 = q.copy()
            q2[kin.index(name)] += eps
            q2 = kin.apply_mimic(q2)
            pose2 = kin.fk(q2, frame)
            assert (pose2[:3, 3] - pose[:3, 3]) / eps == pytest.approx(jac[:3, k], abs=1e-5)


def test_manipulability_is_zero_at_the_wrist_singularity(kin: HsrKinematics) -> None:
    # wrist_flex = 0 aligns arm_roll and wrist_roll: the arm loses a direction
    assert kin.manipulability({"arm_flex_joint": -0.5}) == pytest.approx(0.0, abs=1e-9)
    assert kin.manipulability({"arm_flex_joint": -0.5, "wrist_flex_joint": -1.0}) > 1e-3


def test_unknown_names_raise(kin: HsrKinematics) -> None:
    with pytest.raises(KeyError, match="unknown joint"):
        kin.q_from_dict({"elbow": 1.0})
    with pytest.raises(KeyError, match="unknown frame"):
        kin.fk({}, "no_such_link")


def test_within_limits_and_clamp(kin: HsrKinematics) -> None:
    q = kin.q_from_dict({"arm_flex_joint": 0.5})
    assert not kin.within_limits(q)
    assert kin.within_limits(kin.clamp(q))
    assert kin.clamp(q)[kin.index("arm_flex_joint")] == 0.0
