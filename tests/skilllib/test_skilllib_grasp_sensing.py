"""The skills' view of held / slipped / released: contact ids without grasp sensing, the readings with it."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pytest

from capermoma_bt.grasping.grasp_state import GRIP_MIN_N, grip_force_for_weight
from capermoma_bt.robot.interface import HELD_OBJECT, GripperState, WristWrench
from capermoma_bt.robot.sensing import Sensing
from capermoma_bt.skilllib import (
    HOLD_MONITOR,
    closed_on_object,
    creep_report,
    hand_released,
    held_body,
    lifted_object,
    still_holding,
    tare_wrist,
    weighed_grip,
)

SQUEEZE = 0.876
HELD = GripperState(0.074, False, (), False, effort=SQUEEZE, effort_limit=SQUEEZE)
EMPTY = GripperState(0.0, False, (), False, effort=0.0, effort_limit=SQUEEZE)
CONTACT = GripperState(0.074, False, (7,), True)


@dataclass
class FakeRobot:
    sensing: Sensing
    load: float = 0.0
    moving: bool = False
    t: float = 0.0
    resets: int = 0

    def now(self) -> float:
        return self.t

    def joints_moving(self) -> bool:
        return self.moving

    def wrist_wrench(self) -> WristWrench:
        return WristWrench(self.t, np.array([0.0, 0.0, self.load]), np.zeros(3), np.eye(4))

    def reset_wrist_wrench(self) -> None:
        self.resets += 1


@dataclass
class FakeSkill:
    robot: Any
    services: dict[str, Any] = field(default_factory=dict)

    def now(self) -> float:
        return self.robot.now()


def test_without_grasp_sensing_the_contact_ids_decide() -> None:
    skill = FakeSkill(FakeRobot(Sensing()))
    assert closed_on_object(skill, CONTACT) and lifted_object(skill, CONTACT) and still_holding(skill, CONTACT)
    assert not closed_on_object(skill, HELD)  # no contact ids: nothing held, whatever the width
    assert held_body(skill, CONTACT) == 7
    assert not hand_released(skill, CONTACT) and hand_released(skill, HELD)
    tare_wrist(skill)
    assert skill.robot.resets == 0 and HOLD_MONITOR not in skill.services


def test_without_grasp_sensing_one_finger_keeps_a_lifted_object_until_the_fingers_close_in() -> None:
    # in the carry posture the upper finger's contact comes and goes: the object is still held while
    # the other finger touches it and the hand stands as wide as when it lifted it
    skill = FakeSkill(FakeRobot(Sensing()))
    one_finger = GripperState(0.072, False, (7,), False)
    assert not still_holding(skill, one_finger)  # nothing was lifted: one finger is not a grasp
    skill.services["held_grasp"] = {"grasp": None, "width": 0.074, "bodies": (7,)}
    assert still_holding(skill, one_finger)
    assert not still_holding(skill, GripperState(0.060, False, (7,), False))  # the fingers closed in: it fell
    assert not still_holding(skill, GripperState(0.074, False, (9,), False))  # a finger on something else
    assert not still_holding(skill, GripperState(0.074, False, (), False))


def test_with_grasp_sensing_the_readings_decide_and_no_body_id_is_given() -> None:
    robot = FakeRobot(Sensing(grasp_sensing=True))
    skill = FakeSkill(robot)
    tare_wrist(skill)
    assert robot.resets == 1
    assert closed_on_object(skill, HELD) and not closed_on_object(skill, EMPTY)
    assert not still_holding(skill, HELD)  # nothing was lifted yet
    robot.load = 0.05
    assert not lifted_object(skill, HELD)  # pinched, but no weight came up: slipped
    robot.load = 1.45
    assert lifted_object(skill, HELD) and skill.services[HOLD_MONITOR].weight == 1.45
    assert held_body(skill, HELD) == HELD_OBJECT
    # the fold shakes the reading: the arm moves, only the width counts
    robot.moving, robot.load = True, 0.1
    for k in range(10):
        robot.t = 0.1 * k
        assert still_holding(skill, HELD)
    # standing still, the weight is gone for good: slipped
    robot.moving = False
    robot.t = 2.0
    assert still_holding(skill, HELD)
    robot.t = 2.5
    assert not still_holding(skill, HELD)
    assert hand_released(skill, HELD)
    robot.load = 1.45
    assert not hand_released(skill, HELD)
    tare_wrist(skill)  # the next grasp forgets the weight
    assert HOLD_MONITOR not in skill.services


def test_the_grip_the_weight_needs_comes_from_the_wrist_on_lift() -> None:
    robot = FakeRobot(Sensing(grasp_sensing=True))
    skill = FakeSkill(robot)
    assert weighed_grip(skill) is None  # nothing lifted yet
    robot.load = 9.8  # a 1 kg pitcher
    assert lifted_object(skill, HELD)
    assert weighed_grip(skill) == grip_force_for_weight(9.8) > 12.0
    robot.load = 1.45
    assert lifted_object(skill, HELD) and weighed_grip(skill) == GRIP_MIN_N
    assert weighed_grip(FakeSkill(FakeRobot(Sensing()))) is None  # no wrist sensor: the tree's force


def test_a_creep_out_of_the_fingers_is_reported_each_millimetre_from_a_sensed_trace() -> None:
    robot = FakeRobot(Sensing(grasp_sensing=True), load=1.45)
    skill = FakeSkill(robot)
    assert lifted_object(skill, GripperState(0.0728, False, (), False, effort=SQUEEZE, effort_limit=SQUEEZE))
    # the squeeze settles a little wider, then the apple is pressed out of the pads: the width sinks
    widths = [0.0730, 0.0726, 0.0719, 0.0709, 0.0702, 0.0698, 0.0693, 0.0685, 0.0670]
    reports = [
        creep_report(skill, GripperState(w, False, (), False, effort=SQUEEZE, effort_limit=SQUEEZE)) for w in widths
    ]
    assert [r is not None for r in reports] == [False] * 5 + [True, False, True, True]
    assert reports[5] == pytest.approx(0.0032)  # from the wider width the squeeze settled at, 0.0730
    assert still_holding(skill, GripperState(0.0670, False, (), False))  # the load alone still says held
    assert creep_report(FakeSkill(FakeRobot(Sensing())), HELD) is None
