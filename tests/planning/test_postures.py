"""The carry posture: the wrist rolled so that one finger holds the object from below."""

from __future__ import annotations

import numpy as np
import pytest

from capermoma_bt.planning.postures import carry_posture


def test_carry_posture_closes_the_fingers_vertically():
    from capermoma_bt.planning.kinematics import HsrKinematics

    kin = HsrKinematics()
    q = {
        "odom_x_joint": 0.0,
        "odom_y_joint": 0.0,
        "odom_t_joint": 0.0,
        "arm_lift_joint": 0.2,
        "arm_flex_joint": -1.0,
        "arm_roll_joint": 0.0,
        "wrist_flex_joint": -0.5,
        "wrist_roll_joint": 1.0,
    }
    goal = carry_posture(kin, q)
    T = kin.fk(goal, "hand_palm_link")
    assert abs(T[2, 1]) == pytest.approx(1.0, abs=1e-6)  # closing axis vertical: one finger under the object
    assert goal["arm_lift_joint"] == 0.0 and goal["arm_flex_joint"] == 0.0
    assert np.hypot(*T[:2, 3]) < 0.215  # the hand over the base
