"""The arm's postures for driving: stowed (empty hand) and carrying (an object resting on a finger)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from capermoma_bt.robot import hsrb_model

#: The arm's folded pose for driving: arm up, hand forward and down (the HSR's "go" pose).
STOW_POSE: dict[str, float] = {
    "arm_lift_joint": 0.0,
    "arm_flex_joint": 0.0,
    "arm_roll_joint": -math.pi / 2,
    "wrist_flex_joint": -math.pi / 2,
    "wrist_roll_joint": 0.0,
}


def carry_posture(kin: Any, q: Mapping[str, float], lift: float = 0.0) -> dict[str, float]:
    """The arm folded for driving with an object: the HSR's "go" pose, wrist rolled so the fingers close vertically.

    In the go pose the hand points sideways over the base's front with the closing axis horizontal:
    the object hangs on the pads' friction alone and creeps down under gravity and the base's
    accelerations. A quarter turn of the wrist puts one finger under the object, which then rests
    on it (a normal force, not friction). Of the two quarter turns, the one nearer the wrist's
    present roll.

    Args:
        kin: the kinematics (``fk(q, link)``: :class:`~capermoma_bt.planning.kinematics.HsrKinematics`).
        q: the present configuration (the joints the posture does not set keep their values).
        lift: the arm lift joint's position in the posture, m.
    """
    lo, hi = hsrb_model.joint_limits("wrist_roll_joint")
    best: tuple[float, float, dict[str, float]] | None = None
    for roll in (
        STOW_POSE["wrist_roll_joint"] - math.pi / 2,
        STOW_POSE["wrist_roll_joint"] + math.pi / 2,
        STOW_POSE["wrist_roll_joint"],
    ):
        if not lo <= roll <= hi:
            continue
        goal = {**q, **STOW_POSE, "arm_lift_joint": lift, "wrist_roll_joint": roll}
        vertical = abs(float(kin.fk(goal, "hand_palm_link")[2, 1]))
        key = (round(vertical, 2), -abs(roll - q.get("wrist_roll_joint", 0.0)))
        if best is None or key > best[:2]:
            best = (key[0], key[1], goal)
    assert best is not None
    return best[2]
