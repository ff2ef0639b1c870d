"""Head control: gaze at the target (thesis §4.2.4), or the ablation's alternatives."""

from __future__ import annotations

import numpy as np

from capermoma_bt.framework.skill import InputPort, OutputPort, Status
from capermoma_bt.perception.entropy import EntropyHeadPolicy, to_gray
from capermoma_bt.perception.projection import project
from capermoma_bt.planning.head import solve_head
from capermoma_bt.skilllib import HeadSkill, PerceivingSkill, sense, world_model
from capermoma_bt.skilllib.ports import TARGET_POINT


class Gaze(HeadSkill):
    """Keep the head camera centred on the target while the base moves (runs until halted)."""

    stage = "mapping"

    ports = (
        TARGET_POINT.input("where to look until the tracker has its own estimate", required=False),
        InputPort("tolerance_px", float, default=8.0, description="pixel error within which the head holds still"),
        OutputPort("gaze_error_px", float, description="distance of the target from the image centre, pixels"),
    )

    def start(self) -> None:
        super().start()
        self.pan_tilt: tuple[float, float] | None = None

    def step(self) -> Status:
        model = sense(self, self.model)
        target = model.target_estimate
        if target is None and self.is_set("target_point"):
            target = np.asarray(self.read("target_point"), float)
        if target is None:
            return Status.RUNNING  # nothing to look at yet; keep the head where it is
        q = self.robot.joint_positions()
        current = (q["head_pan_joint"], q["head_tilt_joint"])
        frame = model.frame
        if frame is not None:
            u, v, z = project(np.asarray(target, float), frame)
            intr = frame.intrinsics
            err = float(np.hypot(u - intr.cx, v - intr.cy)) if z > 0 else float("inf")
            self.write("gaze_error_px", err)
            if err <= self.read("tolerance_px"):
                return Status.RUNNING
        pan, tilt = solve_head(
            np.asarray(target, float), self.robot.base_pose(), q["arm_lift_joint"], current, kin=self.kin
        )
        self.robot.command_joints({"head_pan_joint": pan, "head_tilt_joint": tilt})
        return Status.RUNNING


class LookAround(PerceivingSkill):
    """Move the head by image entropy (thesis §4.2.1) until halted: the no-gaze ablation's head."""

    stage = "mapping"

    ports = ()

    def start(self) -> None:
        self.model = world_model(self)
        self.policy = EntropyHeadPolicy()

    def step(self) -> Status:
        model = sense(self, self.model)
        if model.frame is not None:
            q = self.robot.joint_positions()
            pan, tilt = self.policy.next_target(to_gray(model.frame.rgb), q["head_pan_joint"], q["head_tilt_joint"])
            self.robot.command_joints({"head_pan_joint": pan, "head_tilt_joint": tilt})
        return Status.RUNNING


class HoldHead(PerceivingSkill):
    """Hold the head at fixed pan and tilt until halted (keeps sensing): a no-gaze ablation's head."""

    stage = "mapping"

    ports = (
        InputPort("pan", float, default=0.0, description="head pan, radians"),
        InputPort("tilt", float, default=-0.3, description="head tilt, radians (negative looks down)"),
    )

    def start(self) -> None:
        self.model = world_model(self)
        self.robot.command_joints({"head_pan_joint": self.read("pan"), "head_tilt_joint": self.read("tilt")})

    def step(self) -> Status:
        sense(self, self.model)
        return Status.RUNNING
