"""Search for a lost target from where the robot stands (fault tolerance beyond the thesis).

A target that slipped out of the hand, fell off the table and rolled away is no longer where its map
says it is: :class:`MapObject`'s re-acquisition looks for it only near its last estimate and fails
with ``target_lost``. :class:`SearchTarget` then turns the head through a grid of pan and tilt
angles, far and near, down to the floor beside the robot, detecting on every frame, and takes the
target again wherever it lies within ``radius`` of where it was last known. It forgets the target's
old map, so that the next MapObject maps it where it is now.
"""

from __future__ import annotations

import numpy as np

from capermoma_bt.framework.skill import Status
from capermoma_bt.robot import hsrb_model
from capermoma_bt.skilllib import PerceivingSkill, sense, world_model
from capermoma_bt.skilllib.ports import CONFIRMATIONS


def sweep_poses(pans: list[float], tilts: list[float]) -> list[tuple[float, float]]:
    """Head poses ``(pan, tilt)`` row by row, each row reversed from the last (no long swings back).

    Args:
        pans: pan angles of a row, radians.
        tilts: one row per tilt, radians, in the order they are swept.
    """
    poses: list[tuple[float, float]] = []
    for i, tilt in enumerate(tilts):
        row = pans if i % 2 == 0 else list(reversed(pans))
        poses.extend((float(p), float(tilt)) for p in row)
    return poses


def parse_angles(text: str, joint: str) -> list[float]:
    """Comma-separated angles (radians), each clipped to ``joint``'s limits.

    Raises:
        ValueError: when ``text`` holds no number, or one that is not a number.
    """
    lo, hi = hsrb_model.joint_limits(joint)
    values = [float(v) for v in text.split(",") if v.strip()]
    if not values:
        raise ValueError(f"no angles in {text!r}")
    return [float(np.clip(v, lo, hi)) for v in values]


class SearchTarget(PerceivingSkill):
    """Sweep the head over the room and the floor near the robot until the lost target is seen again.

    Ports:
        radius (in float = 2.5): detections within this distance of the last estimate (floor plane, m) may be the target
        confirmations (in shared = 3):
        pans (in str = "0,0.8,1.6,-0.8,-1.6,-2.4,-3.2"): head pan angles of each sweep row, comma-separated radians
        tilts (in str = "-0.55,-0.95,-0.25"): head tilt of each row, comma-separated radians (-0.95 looks at the floor
            beside the robot)
        dwell_s (in float = 0.6): time the head holds each pose once there, sim s
        confirm_s (in float = 3.0): how long the head holds still, at most, for something that may be the target, sim s
        target_point (out object): where the target was found (map frame, metres)
    """

    stage = "mapping"

    shared_ports = (CONFIRMATIONS,)
    budget_s = 90.0

    def start(self) -> None:
        self.model = world_model(self)
        self.robot.stop_base()
        pans = parse_angles(self.read("pans"), "head_pan_joint")
        tilts = parse_angles(self.read("tilts"), "head_tilt_joint")
        self.poses = sweep_poses(pans, tilts)
        self.index = -1
        self.arrived_at: float | None = None
        self.confirming_since: float | None = None
        self.held = -1  # the pose at which the head last held still for a possible target
        # the target may have rolled off its table: forget its map and lock, take it again in a wide circle
        self.model.mapper.reset()
        self.model.map_published = False
        self.model.reacquire(radius=self.read("radius"), confirmations=self.read("confirmations"))
        self._next_pose()

    def _next_pose(self) -> bool:
        self.index += 1
        if self.index >= len(self.poses):
            return False
        pan, tilt = self.poses[self.index]
        self.robot.command_joints({"head_pan_joint": pan, "head_tilt_joint": tilt})
        self.arrived_at = None
        return True

    def step(self) -> Status:
        model = sense(self, self.model)
        now = self.now()
        if model.tracker.locked:
            point = np.asarray(model.target_estimate, float)
            self.write("target_point", point)
            self.log(f"target found again at {np.round(point, 3).tolist()} (head pose {self.index + 1})")
            return Status.SUCCESS
        if model.target_in_view and self.held != self.index:
            # something that may be the target is in view: hold the head (once per pose) and let it confirm
            if self.confirming_since is None:
                self.confirming_since = now
            if now - self.confirming_since < self.read("confirm_s"):
                return Status.RUNNING
            self.held = self.index
        self.confirming_since = None
        if self.arrived_at is None:
            if self.robot.joints_moving():
                return Status.RUNNING
            self.arrived_at = now
        if now - self.arrived_at < self.read("dwell_s"):
            return Status.RUNNING
        if not self._next_pose():
            return self.fail(f"target_lost: not seen from {len(self.poses)} head poses here")
        return Status.RUNNING
