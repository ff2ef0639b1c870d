"""Whole-body and arm-only IK on targets from the FK of random configurations."""

from __future__ import annotations

import numpy as np
import pytest

from capermoma_bt.planning.ik import solve_ik
from capermoma_bt.planning.kinematics import HsrKinematics
from capermoma_bt.robot import hsrb_model

Q0 = {"arm_lift_joint": 0.1, "arm_flex_joint": -0.3, "wrist_flex_joint": -1.2}


def _random_arm(rng: np.random.Generator) -> dict[str, float]:
    return {n: float(rng.uniform(*hsrb_model.joint_limits(n))) for n in hsrb_model.ARM_JOINTS}


def _check(kin: HsrKinematics, result, target: np.ndarray) -> None:
    """The reported errors are the real ones, and q obeys the limits and the mimic."""
    pose = kin.fk(result.q, "hand_palm_link")
    assert np.linalg.norm(pose[:3, 3] - target[:3, 3]) == pytest.approx(result.pos_err, abs=1e-9)
    assert kin.within_limits(result.q)
    assert result.q["torso_lift_joint"] == pytest.approx(0.5 * result.q["arm_lift_joint"])


def test_whole_body_random_reachable_targets(kin: HsrKinematics) -> None:
    rng = np.random.default_rng(1)
    solved = 0
    for i in range(200):
        q = _random_arm(rng)
        q.update(
            odom_x_joint=rng.uniform(-0.5, 0.5),
            odom_y_joint=rng.uniform(-0.5, 0.5),
            odom_t_joint=rng.uniform(-1.0, 1.0),
        )
        target = kin.fk(q, "hand_palm_link")
        result = solve_ik(kin, target, q0=Q0, use_base=True, seed=i)
        _check(kin, result, target)
        if result.success:
            assert result.pos_err <= 0.002 and result.rot_err <= 0.02
            solved += 1
    assert solved > 190  # > 95 %


def test_arm_only_random_reachable_targets_keeps_base(kin: HsrKinematics) -> None:
    rng = np.random.default_rng(2)
    solved = 0
    base = {"odom_x_joint": 0.3, "odom_y_joint": -0.2, "odom_t_joint": 0.4}
    for i in range(200):
        q = {**_random_arm(rng), **base}
        target = kin.fk(q, "hand_palm_link")
        result = solve_ik(kin, target, q0={**Q0, **base}, use_base=False, seed=i)
        _check(kin, result, target)
        assert {k: result.q[k] for k in base} == pytest.approx(base)
        solved += result.success
    assert solved > 190


def test_unreachable_target_reports_failure(kin: HsrKinematics) -> None:
    target = np.eye(4)
    target[:3, 3] = [0.5, 0.0, 2.5]  # far above the highest palm position (about 1.5 m)
    result = solve_ik(kin, target, q0=Q0, use_base=True, max_iters=100, restarts=2)
    assert not result.success
    assert result.pos_err > 0.5


def test_base_bounds_are_respected(kin: HsrKinematics) -> None:
    target = kin.fk({"odom_x_joint": 1.0, "arm_flex_joint": -1.57}, "hand_palm_link")
    result = solve_ik(kin, target, q0=Q0, base_bounds=((-0.2, 0.2), (-0.2, 0.2)))
    assert -0.2 - 1e-12 <= result.q["odom_x_joint"] <= 0.2 + 1e-12
    assert not result.success  # 1 m away with the base held within 0.2 m: out of the arm's reach


def test_deterministic(kin: HsrKinematics) -> None:
    target = kin.fk({"arm_flex_joint": -2.0, "wrist_flex_joint": 0.5, "arm_roll_joint": 1.0}, "hand_palm_link")
    a = solve_ik(kin, target, q0=Q0, use_base=False, seed=5)
    b = solve_ik(kin, target, q0=Q0, use_base=False, seed=5)
    assert a == b
