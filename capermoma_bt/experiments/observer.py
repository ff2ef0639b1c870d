"""Watching the simulation between ticks: the ground truth a trial is judged by, and its trajectory digest."""

from __future__ import annotations

import hashlib
import struct
from dataclasses import dataclass, field
from typing import Any

import numpy as np


@dataclass
class TrialObserver:
    """The simulation the runner steps, with the ground truth sampled after every step."""

    session: Any
    #: the trial's fault injector (:mod:`capermoma_bt.faults`), told of every step; None without faults
    faults: Any = None
    lifted_ever: bool = False
    lifted_at: float | None = None
    path: list[tuple[float, float, float]] = field(default_factory=list)
    #: A running SHA-256 over the state after every step (sim time, base pose, joint positions, the
    #: target's true pose), bit for bit: two trials with the same digest moved the same, tick for tick.
    trajectory: Any = field(default_factory=hashlib.sha256)

    def now(self) -> float:
        return self.session.now()

    def step(self, dt: float) -> float:
        t = self.session.step(dt)
        # The simulator renders the head camera and casts the laser here, between ticks: on a real
        # robot the sensors deliver these, so their cost must not count as the skills' compute time.
        robot = self.session.robot
        robot.camera_frame()
        robot.laser_scan()
        if self.faults is not None:
            self.faults.after_step(t)
        gt = self.session.world.ground_truth
        if gt.lifted():
            if not self.lifted_ever:
                self.lifted_at = t
            self.lifted_ever = True
        pose = self.session.robot.base_pose()
        self.path.append((pose.x, pose.y, pose.theta))
        joints = robot.joint_positions()
        target, orientation = gt.pose(gt.target_name)
        values = [
            t,
            pose.x,
            pose.y,
            pose.theta,
            *(joints[name] for name in sorted(joints)),
            *np.asarray(target, float).tolist(),
            *np.asarray(orientation, float).tolist(),
        ]
        self.trajectory.update(struct.pack(f"<{len(values)}d", *values))
        return t

    def trajectory_sha256(self) -> str:
        """The digest of the trajectory so far (hex)."""
        return self.trajectory.hexdigest()

    def state_digest(self) -> str:
        """The first 16 hex digits of :meth:`trajectory_sha256`: the runner writes it into each tick record."""
        return self.trajectory.hexdigest()[:16]

    def close(self) -> None:
        self.session.close()
