"""Following a base path: pure pursuit for an omnidirectional base, with a heading of its own."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from capermoma_bt.geometry import wrap_angle
from capermoma_bt.planning.path2d import GridChecker, Path2D
from capermoma_bt.robot import hsrb_model
from capermoma_bt.robot.interface import Pose2D


@dataclass(frozen=True)
class FollowerConfig:
    """Parameters of :class:`PathFollower`; limits default to the HSR's (hsrb_model)."""

    lookahead: float = 0.12  # pure-pursuit carrot distance, m (short: omnidirectional base tracks tightly)
    max_vel_xy: float = hsrb_model.BASE_MAX_VEL_XY  # norm of (vx, vy), m/s
    max_vel_theta: float = hsrb_model.BASE_MAX_VEL_THETA  # rad/s
    max_acc_xy: float = hsrb_model.BASE_MAX_ACC_XY  # m/s^2
    max_acc_theta: float = hsrb_model.BASE_MAX_ACC_THETA  # rad/s^2
    decel_xy: float = 0.6  # planned braking toward the goal, m/s^2 (gentler than the limit)
    decel_theta: float = 3.0  # planned braking of the turn, rad/s^2
    k_position: float = 1.5  # 1/s, final approach gain
    k_heading: float = 2.5  # 1/s, heading gain
    pos_tol: float = 0.03  # m
    heading_tol: float = 0.05  # rad
    final_heading_radius: float = 0.5  # m before the goal where the final heading takes over


class PathFollower:
    """Pure pursuit for an omnidirectional base, with a heading of its own.

    Translation follows a carrot ``lookahead`` metres ahead of the robot's projection on the
    path and slows down to stop at the goal; rotation independently turns the base toward
    ``face_point`` (keep a target in view while driving), else along the direction of travel
    and, in the last ``final_heading_radius`` metres, toward ``final_heading``. Commands are in
    the base frame, within the speed and acceleration limits of :class:`FollowerConfig`.

    Args:
        path: the path to follow.
        final_heading: heading (rad, map) to end with; None: keep the last travel direction
            (or face ``face_point``).
        face_point: a map (x, y) to keep the base's +x pointed at, the whole way.
        config: gains, tolerances and limits.
    """

    def __init__(
        self,
        path: Path2D,
        *,
        final_heading: float | None = None,
        face_point: Sequence[float] | np.ndarray | None = None,
        config: FollowerConfig = FollowerConfig(),
    ) -> None:
        self.path = path
        self.final_heading = final_heading
        self.face_point = None if face_point is None else np.asarray(face_point, dtype=float).reshape(2)
        self.config = config
        self.progress = 0.0
        self._last_cmd = np.zeros(3)
        self._length = path.length()

    # -------------------------------------------------------------------- heading goal
    def desired_heading(self, pose: Pose2D) -> float:
        xy = np.array([pose.x, pose.y])
        if self.face_point is not None:
            d = self.face_point - xy
            if float(np.linalg.norm(d)) > 1e-3:
                return math.atan2(d[1], d[0])
            return pose.theta
        remaining = float(np.linalg.norm(self.path.goal - xy))
        if self.final_heading is not None and (
            remaining < self.config.final_heading_radius or self._length < self.config.final_heading_radius
        ):
            return float(self.final_heading)
        tangent = self.path.tangent_at(self.progress)
        return math.atan2(tangent[1], tangent[0])

    def _goal_heading(self, pose: Pose2D) -> float | None:
        """The heading that ``done`` checks (None: any)."""
        if self.face_point is not None:
            d = self.face_point - self.path.goal
            return math.atan2(d[1], d[0]) if float(np.linalg.norm(d)) > 1e-3 else None
        return None if self.final_heading is None else float(self.final_heading)

    # -------------------------------------------------------------------- stepping
    def step(self, pose: Pose2D, velocity: Sequence[float] | None, dt: float) -> tuple[float, float, float]:
        """The base-frame command (vx, vy, wz) for the next ``dt`` seconds.

        Args:
            pose: present base pose (map).
            velocity: present base-frame velocity (vx, vy, wz) if measured; None: the last
                command is assumed to have been reached (the acceleration ramp starts there).
            dt: control period, seconds (> 0).
        """
        cfg = self.config
        xy = np.array([pose.x, pose.y])
        window_back, window_ahead = 0.25, cfg.lookahead + 0.5
        self.progress = max(
            self.progress, self.path.project(xy, self.progress - window_back, self.progress + window_ahead)
        )
        goal = self.path.goal
        to_goal = goal - xy
        dist_goal = float(np.linalg.norm(to_goal))
        remaining = max(self._length - self.progress, 0.0)
        if remaining + 1e-9 < cfg.lookahead or dist_goal < cfg.lookahead * 0.5:
            carrot = goal
        else:
            carrot = self.path.point_at(self.progress + cfg.lookahead)
        to_carrot = carrot - xy
        n = float(np.linalg.norm(to_carrot))
        # brake so as to stop at the goal: v = sqrt(2 a d) far out, proportional close in
        brake_dist = max(remaining, dist_goal)
        speed = min(cfg.max_vel_xy, math.sqrt(2.0 * cfg.decel_xy * brake_dist))
        if carrot is goal:
            speed = min(speed, cfg.k_position * dist_goal)
        if dist_goal < cfg.pos_tol * 0.5:
            speed = 0.0
        v_map = (to_carrot / n) * speed if n > 1e-9 else np.zeros(2)
        # heading
        err = wrap_angle(self.desired_heading(pose) - pose.theta)
        wz = math.copysign(
            min(cfg.max_vel_theta, cfg.k_heading * abs(err), math.sqrt(2.0 * cfg.decel_theta * abs(err))), err
        )
        # the command is in the base frame; rotate by the heading at mid-step so that the
        # map-frame motion matches while turning
        mid = pose.theta + 0.5 * wz * dt
        c, s = math.cos(mid), math.sin(mid)
        cmd = np.array([c * v_map[0] + s * v_map[1], -s * v_map[0] + c * v_map[1], wz])
        return self._limit(cmd, velocity, dt)

    def _limit(self, cmd: np.ndarray, velocity: Sequence[float] | None, dt: float) -> tuple[float, float, float]:
        cfg = self.config
        prev = self._last_cmd if velocity is None else np.asarray(velocity, dtype=float)
        # acceleration: the (vx, vy) change as a vector, the turn rate separately
        dv = cmd[:2] - prev[:2]
        max_dv = cfg.max_acc_xy * dt
        ndv = float(np.linalg.norm(dv))
        if ndv > max_dv:
            dv *= max_dv / ndv
        v = prev[:2] + dv
        nv = float(np.linalg.norm(v))
        if nv > cfg.max_vel_xy:
            v *= cfg.max_vel_xy / nv
        w = prev[2] + float(np.clip(cmd[2] - prev[2], -cfg.max_acc_theta * dt, cfg.max_acc_theta * dt))
        w = float(np.clip(w, -cfg.max_vel_theta, cfg.max_vel_theta))
        self._last_cmd = np.array([v[0], v[1], w])
        return float(v[0]), float(v[1]), w

    # -------------------------------------------------------------------- status
    def done(self, pose: Pose2D) -> bool:
        """At the goal within ``pos_tol`` and, where a heading is asked for, ``heading_tol``."""
        if float(np.hypot(pose.x - self.path.goal[0], pose.y - self.path.goal[1])) > self.config.pos_tol:
            return False
        heading = self._goal_heading(pose)
        return heading is None or abs(wrap_angle(heading - pose.theta)) <= self.config.heading_tol

    def blocked_ahead(
        self,
        blocked: np.ndarray,
        resolution: float,
        origin_xy: Sequence[float],
        *,
        horizon: float = 1.5,
        ignore_within: float = 0.0,
    ) -> bool:
        """Whether the next ``horizon`` metres of the path cross a blocked cell of a (new) grid.

        The escape leg at the path's start is skipped, and so are points within
        ``ignore_within`` metres of the progress point (a robot inside fresh inflation around
        itself should not stop for that). True means: replan.
        """
        grid = GridChecker(blocked, resolution, origin_xy)
        s0 = max(self.progress, self.path.escape_length) + ignore_within
        s1 = min(self.progress + horizon, self._length)
        if s1 <= s0:
            return False
        samples = np.array(
            [self.path.point_at(s) for s in np.arange(s0, s1, 0.5 * resolution)] + [self.path.point_at(s1)]
        )
        return bool(np.any(grid.blocked_at(samples)))
