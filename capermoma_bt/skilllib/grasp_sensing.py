"""Whether the hand holds the object, as the skills ask it: by contact ids, or as the HSR senses it.

Without the ``grasp_sensing`` realism step (``--sensing``, docs/robot.md) the simulator's finger
contacts answer (:func:`~capermoma_bt.skilllib.robot_state.holding`), as before. With it, the hand
motor's width and effort and the wrist force/torque sensor answer, through the pure decisions of
:mod:`capermoma_bt.grasping.grasp_state`: the sensor is zeroed with the hand empty before closing,
the weight that appears on the lift is kept (``services["hold_monitor"]``) and watched while the
object is carried. What is held is "the target that was grasped": no body id reaches a skill.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from capermoma_bt.grasping.grasp_state import (
    CREEP_M,
    GraspVerdict,
    HoldMonitor,
    after_closing,
    after_lift,
    grip_force_for_weight,
)
from capermoma_bt.robot.interface import HELD_OBJECT, AttachedCloud
from capermoma_bt.skilllib.robot_state import holding
from capermoma_bt.skilllib.services import world_model

#: The services key of the run's :class:`HoldMonitor` (set on a lift, read while carrying).
HOLD_MONITOR = "hold_monitor"


def grasp_sensing_on(robot: Any) -> bool:
    """Whether the robot runs with the ``grasp_sensing`` step (a robot without ``sensing``: no)."""
    return bool(getattr(getattr(robot, "sensing", None), "grasp_sensing", False))


def wrist_load(robot: Any) -> float:
    """The wrist's upward force in the map frame (N): the weight of what the hand holds up."""
    return float(robot.wrist_wrench().force_map()[2])


#: How long the hand must have been still before the wrist sensor is zeroed (s of sim time): the
#: reading rings for a moment after the arm stops.
TARE_SETTLE_S = 0.5


def ready_to_tare(skill: Any, since: float) -> bool:
    """Whether the hand is still enough to zero the wrist sensor (always, without grasp sensing).

    Args:
        skill: the skill (its robot and clock).
        since: sim time since when the skill has waited.
    """
    robot = skill.robot
    if not grasp_sensing_on(robot):
        return True
    return not robot.joints_moving() and skill.now() - since >= TARE_SETTLE_S


def tare_wrist(skill: Any) -> None:
    """Zero the wrist sensor with the hand empty and still, and forget the last held weight."""
    if grasp_sensing_on(skill.robot):
        skill.robot.reset_wrist_wrench()
        skill.services.pop(HOLD_MONITOR, None)


def fingers_on_something(skill: Any, state: Any) -> bool:
    """After closing: something is between the fingers (contacts; or width and motor effort)."""
    if not grasp_sensing_on(skill.robot):
        return bool(state.both_fingers_in_contact)
    return after_closing(state.width, state.effort, state.effort_limit) is GraspVerdict.HELD


def closed_on_object(skill: Any, state: Any) -> bool:
    """After closing a grasp: held (``False``: missed)."""
    if not grasp_sensing_on(skill.robot):
        return holding(state)
    return after_closing(state.width, state.effort, state.effort_limit) is GraspVerdict.HELD


def lifted_object(skill: Any, state: Any) -> bool:
    """After the lift: still held (``False``: slipped); with grasp sensing, keeps the weight seen."""
    if not grasp_sensing_on(skill.robot):
        return holding(state)
    load = wrist_load(skill.robot)
    if after_lift(state.width, load) is not GraspVerdict.HELD:
        return False
    skill.services[HOLD_MONITOR] = HoldMonitor(weight=load, width=float(state.width))
    return True


def weighed_grip(skill: Any) -> float | None:
    """The squeeze (N) the weight measured on the lift needs (None without grasp sensing or a lift)."""
    monitor: HoldMonitor | None = skill.services.get(HOLD_MONITOR)
    if not grasp_sensing_on(skill.robot) or monitor is None:
        return None
    return grip_force_for_weight(monitor.weight)


def creep_since_lift(skill: Any, state: Any) -> float:
    """How far (m) the fingers closed in on the held object since the lift (0 without grasp sensing).

    The width the fingers settle at under a new squeeze (a lighter grip after weighing) becomes
    the reference: only closing in past it counts.
    """
    monitor: HoldMonitor | None = skill.services.get(HOLD_MONITOR)
    if not grasp_sensing_on(skill.robot) or monitor is None:
        return 0.0
    if monitor.width is None or state.width > monitor.width:
        monitor.width = float(state.width)
    return monitor.creep(state.width)


def creep_report(skill: Any, state: Any) -> float | None:
    """While carrying: the creep (m) to report, when it passed the last one reported by a millimetre.

    The creep (:func:`creep_since_lift`) beyond :data:`~capermoma_bt.grasping.grasp_state.CREEP_M`
    means the object is being squeezed out of the pads (a grasp off its widest section); None
    when there is nothing new to report.
    """
    creep = creep_since_lift(skill, state)
    monitor: HoldMonitor | None = skill.services.get(HOLD_MONITOR)
    if monitor is None or creep <= CREEP_M or creep < monitor.reported + 0.001:
        return None
    monitor.reported = creep
    return creep


#: While carrying (contact ids): how far (m) the fingers may have closed in past the width they
#: lifted the object at while only one of them touches it.
HELD_WIDTH_SLACK = 0.005


def _one_finger_keeps_it(skill: Any, state: Any) -> bool:
    """One finger still touches the lifted object and the fingers have not closed in on its place.

    In the carry posture the object rests on the lower finger; the upper finger's contact comes
    and goes for a physics step as the base turns and brakes, while the object stays where it was
    in the hand. An object that fell lets the force-controlled fingers close in (or touches none).
    """
    held = skill.services.get("held_grasp")
    if not held or not state.contact_bodies:
        return False
    touched = set(state.contact_bodies) & set(held.get("bodies", ()))
    return bool(touched) and float(state.width) >= float(held["width"]) - HELD_WIDTH_SLACK


def still_holding(skill: Any, state: Any) -> bool:
    """While carrying: the object is still in the hand (``False``: it slipped or was never lifted).

    Without grasp sensing: both fingers touch it, or one does and the fingers still stand as wide
    as when it was lifted (:func:`_one_finger_keeps_it`).
    """
    if not grasp_sensing_on(skill.robot):
        return holding(state) or _one_finger_keeps_it(skill, state)
    monitor: HoldMonitor | None = skill.services.get(HOLD_MONITOR)
    if monitor is None:
        return False
    robot = skill.robot
    still = not robot.joints_moving()
    return monitor.update(robot.now(), state.width, wrist_load(robot), arm_still=still) is GraspVerdict.HELD


def hand_released(skill: Any, state: Any) -> bool:
    """After opening to place: the object left the hand (contacts; or its weight left the wrist)."""
    if not grasp_sensing_on(skill.robot):
        return not state.contact_bodies
    monitor: HoldMonitor | None = skill.services.get(HOLD_MONITOR)
    return monitor is None or monitor.released(wrist_load(skill.robot))


def hand_reading(skill: Any, state: Any) -> str:
    """What the hand measures, for a failure's message: the width, and with grasp sensing effort and load."""
    if not grasp_sensing_on(skill.robot):
        return f"width {state.width:.3f} m"
    return (
        f"width {state.width:.3f} m, effort {state.effort:.2f} of {state.effort_limit:.2f} N m, "
        f"wrist load {wrist_load(skill.robot):.2f} N"
    )


#: The held object's cloud is thinned to one point per cube of this side (m) for the collision checker.
HELD_CLOUD_SPACING = 0.01


def held_cloud(skill: Any) -> AttachedCloud | None:
    """The robot's own model of what it holds: its TSDF cloud of the target, in the palm frame at closing.

    None when there is no executed grasp (``services["held_grasp"]``) or no target cloud.
    """
    held = skill.services.get("held_grasp")
    points, _ = world_model(skill).mapper.target_cloud()
    if not held or not len(points):
        return None
    T_palm = np.asarray(held["grasp"].pose, float)
    _, keep = np.unique(np.floor(points / HELD_CLOUD_SPACING).astype(np.int64), axis=0, return_index=True)
    local = (points[np.sort(keep)] - T_palm[:3, 3]) @ T_palm[:3, :3]
    return AttachedCloud(local)


def held_body(skill: Any, state: Any) -> int | str | AttachedCloud | None:
    """What the collision checker should carry with the hand: a contact id, :data:`HELD_OBJECT`, or
    with the ``perceived_scene`` step the robot's own model of the object (:func:`held_cloud`)."""
    if getattr(getattr(skill.robot, "sensing", None), "perceived_scene", False):
        return held_cloud(skill)
    if not grasp_sensing_on(skill.robot):
        return state.contact_bodies[0] if state.contact_bodies else None
    return HELD_OBJECT
