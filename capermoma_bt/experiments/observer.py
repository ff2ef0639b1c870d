"""Watching the simulation between ticks: the ground truth a trial is judged by, and its trajectory digest."""

from __future__ import annotations

import hashlib
import struct
from dataclasses import dataclass, field
from typing import Any

import numpy as np

#: what :meth:`TrialObserver.localisation_metrics` reports under ``--sensing odometry`` (metrics and CSV columns)
LOCALISATION_METRICS: tuple[str, ...] = (
    "localisation_error_median_m",
    "localisation_error_max_m",
    "localisation_error_final_m",
    "localisation_heading_error_max_rad",
)


@dataclass
class TrialObserver:
    """The simulation the runner steps, with the ground truth sampled after every step."""

    session: Any
    #: the trial's fault injector (:mod:`capermoma_bt.faults`), told of every step; None without faults
    faults: Any = None
    lifted_ever: bool = False
    lifted_at: float | None = None
    #: the true base pose after every step
    path: list[tuple[float, float, float]] = field(default_factory=list)
    #: under ``--sensing odometry``: the estimate's (position m, heading rad) error after every step
    localisation_errors: list[tuple[float, float]] = field(default_factory=list)
    #: A running SHA-256 over the state after every step (sim time, base pose, joint positions, the
    #: target's true pose), bit for bit: two trials with the same digest moved the same, tick for tick.
    trajectory: Any = field(default_factory=hashlib.sha256)

    def now(self) -> float:
        return self.session.now()

    def step(self, dt: float) -> float:
        t = self.session.step(dt)
        # The simulator renders the head camera and casts the laser here, between ticks, when the
        # last tick read them: on a real robot the sensors deliver these, so their cost must not
        # count as the skills' compute time. Faults may move the scene right after (a push): the
        # frames are rendered before, as the sensors saw it.
        robot = self.session.robot
        robot.sensors_between_ticks(every_sensor=self.faults is not None)
        if self.faults is not None:
            self.faults.after_step(t)
        gt = self.session.world.ground_truth
        if gt.lifted():
            if not self.lifted_ever:
                self.lifted_at = t
            self.lifted_ever = True
        pose = gt.base_pose()
        self.path.append((pose.x, pose.y, pose.theta))
        error = robot.localisation_error()
        if error is not None:
            self.localisation_errors.append(error)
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

    def localisation_metrics(self) -> dict[str, float]:
        """Under ``--sensing odometry``: the estimate's position error over the trial's steps (median, max,
        final, m) and its largest heading error (rad); empty when the robot knew its true pose."""
        if not self.localisation_errors:
            return {}
        xy = np.array([e[0] for e in self.localisation_errors])
        heading = np.array([e[1] for e in self.localisation_errors])
        return {
            "localisation_error_median_m": round(float(np.median(xy)), 4),
            "localisation_error_max_m": round(float(xy.max()), 4),
            "localisation_error_final_m": round(float(xy[-1]), 4),
            "localisation_heading_error_max_rad": round(float(heading.max()), 4),
        }

    def trajectory_sha256(self) -> str:
        """The digest of the trajectory so far (hex)."""
        return self.trajectory.hexdigest()

    def state_digest(self) -> str:
        """The first 16 hex digits of :meth:`trajectory_sha256`: the runner writes it into each tick record."""
        return self.trajectory.hexdigest()[:16]

    def close(self) -> None:
        self.session.close()
