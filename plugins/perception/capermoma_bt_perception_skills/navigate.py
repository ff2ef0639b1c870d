"""NavigateTo: OMPL planning on the inflated occupancy grid, smoothed path, replanning."""

from __future__ import annotations

import numpy as np

from capermoma_bt.framework.skill import Status
from capermoma_bt.planning.execution import BaseDriver
from capermoma_bt.planning.navigator import Navigator, NavStatus
from capermoma_bt.robot.interface import Pose2D
from capermoma_bt.skilllib import PerceivingSkill, drive, sense, world_model
from capermoma_bt.skilllib.ports import FACE_TARGET, FINAL_POSE, GOAL


class NavigateTo(PerceivingSkill):
    """Drive to a base pose on the map, replanning when the map changes; fails with a reason.

    Ports:
        goal (in shared):
        face_target (in shared = False):
        position_tolerance (in float = 0.03): metres
        heading_tolerance (in float = 0.05): radians
        final_pose (out shared):
    """

    stage = "navigation"

    shared_ports = (GOAL, FACE_TARGET, FINAL_POSE)
    budget_s = 240.0

    def start(self) -> None:
        self.model = world_model(self)
        goal: Pose2D = self.read("goal")
        face = None
        if self.read("face_target") and self.model.target_estimate is not None:
            face = np.asarray(self.model.target_estimate)[:2]
        self.driver = BaseDriver(
            self.robot,
            Navigator(
                goal,
                face_point=face,
                seed=int(self.rng.integers(1 << 30)),
                position_tolerance=self.read("position_tolerance"),
                heading_tolerance=self.read("heading_tolerance"),
            ),
        )

    def step(self) -> Status:
        model = sense(self, self.model)
        step = drive(self, self.driver, model)
        if step.status is NavStatus.ARRIVED:
            self.write("final_pose", self.robot.base_pose())
            return Status.SUCCESS
        if step.status is NavStatus.FAILED:
            return self.fail(f"navigation_failed: {step.reason}")
        return Status.RUNNING

    def stop(self, new_status: Status) -> None:
        self.robot.stop_base()
