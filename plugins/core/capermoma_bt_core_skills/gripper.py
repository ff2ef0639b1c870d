"""Gripper."""

from __future__ import annotations

from capermoma_bt.framework.skill import Skill, Status
from capermoma_bt.skilllib import fingers_on_something


class OpenGripper(Skill):
    """Open the gripper to a fingertip separation and wait until it stops.

    Ports:
        width (in float = 0.135): fingertip separation, metres (max 0.135)
    """

    stage = "grasp"

    def start(self) -> None:
        self.robot.open_gripper(self.read("width"))

    def step(self) -> Status:
        return Status.RUNNING if self.robot.gripper_state().moving else Status.SUCCESS


class CloseGripper(Skill):
    """Close the gripper with a force and wait until the fingers stop.

    Ports:
        force (in float = 10.0): grasp force, newtons
        require_contact (in bool = False): fail unless both fingers touch something when they stop
        width (out float): fingertip separation when the fingers stopped
    """

    stage = "grasp"

    def start(self) -> None:
        self.robot.close_gripper(self.read("force"))

    def step(self) -> Status:
        state = self.robot.gripper_state()
        if state.moving:
            return Status.RUNNING
        self.write("width", state.width)
        if self.read("require_contact") and not fingers_on_something(self, state):
            return self.fail("nothing between the fingers")
        return Status.SUCCESS
