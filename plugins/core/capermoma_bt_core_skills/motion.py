"""Base and joint motion."""

from __future__ import annotations

import math

from capermoma_bt.framework.skill import Skill, Status
from capermoma_bt.robot.hsrb_model import BASE_MAX_VEL_THETA, BASE_MAX_VEL_XY
from capermoma_bt.robot.interface import Pose2D
from capermoma_bt.skilllib.ports import FINAL_POSE, GOAL


def _wrap(angle: float) -> float:
    return math.atan2(math.sin(angle), math.cos(angle))


class MoveBase(Skill):
    """Drive the base to a pose on the floor with a go-to-pose controller (no obstacle avoidance).

    Ports:
        goal (in shared, optional): else x, y and theta
        x (in float, optional): goal x in the map frame, metres
        y (in float, optional): goal y in the map frame, metres
        theta (in float = 0.0): goal heading, radians
        xy_tolerance (in float = 0.05): position tolerance, metres
        theta_tolerance (in float = 0.05): heading tolerance, radians
        final_pose (out shared):
    """

    stage = "navigation"

    shared_ports = (GOAL, FINAL_POSE)
    #: Proportional gains (1/s): the speed limits of the robot bound the result anyway.
    K_LINEAR = 1.5
    K_ANGULAR = 2.0

    def start(self) -> None:
        if self.is_set("goal"):
            self.goal: Pose2D = self.read("goal")
        else:
            self.goal = Pose2D(self.read("x"), self.read("y"), self.read("theta"))
        self.robot.clear_base_contact()

    def step(self) -> Status:
        if self.robot.base_in_contact():
            self.robot.stop_base()
            return self.fail("the base bumped into something")
        pose = self.robot.base_pose()
        dx, dy = self.goal.x - pose.x, self.goal.y - pose.y
        dtheta = _wrap(self.goal.theta - pose.theta)
        if math.hypot(dx, dy) <= self.read("xy_tolerance") and abs(dtheta) <= self.read("theta_tolerance"):
            self.robot.stop_base()
            self.write("final_pose", pose)
            return Status.SUCCESS
        # Velocity toward the goal in the map frame, expressed in the base frame (the base is holonomic).
        c, s = math.cos(pose.theta), math.sin(pose.theta)
        vx, vy = self.K_LINEAR * (c * dx + s * dy), self.K_LINEAR * (-s * dx + c * dy)
        # Ask for no more than the HSR can do (the robot would clip it anyway, less gracefully).
        scale = min(1.0, BASE_MAX_VEL_XY / max(math.hypot(vx, vy), 1e-12))
        wz = max(-BASE_MAX_VEL_THETA, min(BASE_MAX_VEL_THETA, self.K_ANGULAR * dtheta))
        self.robot.set_base_velocity(vx * scale, vy * scale, wz)
        return Status.RUNNING

    def stop(self, new_status: Status) -> None:
        self.robot.stop_base()


def parse_joint_targets(text: str) -> dict[str, float]:
    """``"arm_lift_joint=0.3; head_tilt_joint=-0.5"`` -> ``{"arm_lift_joint": 0.3, ...}``."""
    targets: dict[str, float] = {}
    for part in text.replace(",", ";").split(";"):
        if not part.strip():
            continue
        name, sep, value = part.partition("=")
        if not sep:
            raise ValueError(f"'{part.strip()}' is not joint=value")
        try:
            targets[name.strip()] = float(value)
        except ValueError:
            raise ValueError(f"'{value.strip()}' (for {name.strip()}) is not a number") from None
    if not targets:
        raise ValueError("no joint targets given")
    return targets


class MoveJoints(Skill):
    """Move named joints to targets at their velocity limits (times speed_scale).

    Ports:
        targets (in str): joint targets as 'joint=value;joint=value' (rad or m)
        speed_scale (in float = 1.0): fraction of the velocity limits, (0, 1]
        reached (out object): the targets after clipping to the joint limits
    """

    def start(self) -> None:
        self.error: str | None = None
        try:
            targets = parse_joint_targets(self.read("targets"))
            self.commanded = self.robot.command_joints(targets, speed_scale=self.read("speed_scale"))
        except (ValueError, KeyError) as err:
            self.error = str(err.args[0]) if err.args else type(err).__name__

    def step(self) -> Status:
        if self.error:
            return self.fail(f"targets: {self.error}")
        if self.robot.joints_moving():
            return Status.RUNNING
        self.write("reached", dict(self.commanded))
        return Status.SUCCESS
