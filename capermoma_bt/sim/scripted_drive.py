"""A scripted drive of every part of the robot: base forward and turn, head pan/tilt, arm, gripper.

Used by ``scripts/scripted_drive.py`` (headless or ``--gui``) and by the tests. Each step waits
on the robot's own "done" signals over sim time, and records how long it took in sim seconds.
"""

from __future__ import annotations

import math
from typing import Any

from capermoma_bt.robot.interface import Pose2D


def run_scripted_drive(
    sim, *, forward: float = 0.6, turn: float = math.pi / 2, timeout: float = 20.0
) -> list[dict[str, Any]]:
    """Drive ``sim`` (a SimSession) through the script; one record per step (name, sim s, result)."""
    robot = sim.robot
    log: list[dict[str, Any]] = []

    def wait(name: str, done, **result) -> None:
        t0 = sim.now()
        ok = sim.run_until(done, timeout=timeout, dt=0.05)
        log.append({"step": name, "sim_s": round(sim.now() - t0, 3), "ok": ok, **result})

    start = robot.base_pose()
    goal = Pose2D(start.x + forward * math.cos(start.theta), start.y + forward * math.sin(start.theta), start.theta)
    robot.move_base_to(goal)
    wait("base forward", lambda: not robot.base_moving(), goal=(goal.x, goal.y))
    b = robot.base_pose()
    robot.move_base_to(Pose2D(b.x, b.y, b.theta + turn))
    wait("base turn", lambda: not robot.base_moving(), turn=turn)
    robot.command_trajectory(
        [
            {"head_pan_joint": 0.8, "head_tilt_joint": -0.4},
            {"head_pan_joint": -0.8},
            {"head_pan_joint": 0.0, "head_tilt_joint": 0.0},
        ]
    )
    wait("head pan/tilt", lambda: not robot.joints_moving())
    robot.command_joints({"arm_lift_joint": 0.3, "arm_flex_joint": -1.2, "wrist_flex_joint": -0.4})
    wait("arm to pose", lambda: not robot.joints_moving())
    robot.open_gripper()
    wait("gripper open", lambda: not robot.gripper_state().moving, width=None)
    log[-1]["width"] = round(robot.gripper_state().width, 4)
    robot.close_gripper()
    wait("gripper close", lambda: not robot.gripper_state().moving, width=None)
    log[-1]["width"] = round(robot.gripper_state().width, 4)
    robot.command_joints({"arm_lift_joint": 0.0, "arm_flex_joint": 0.0, "wrist_flex_joint": -math.pi / 2})
    wait("arm back", lambda: not robot.joints_moving())
    return log
