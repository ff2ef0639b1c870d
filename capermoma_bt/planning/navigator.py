"""Going somewhere on a map that changes: plan, follow, replan, and say why when it cannot.

:class:`Navigator` is the stateful part of base navigation that several skills share (explore,
approach, navigate to a base placement, carry to a place target). It owns no robot: each call
of :meth:`Navigator.step` is given the pose, the present planning grid and whether the base
touched something, and answers with a base-frame velocity command and a status. Plans come from
:func:`capermoma_bt.planning.navigation.plan_path_result` (OMPL) and are followed by
:class:`~capermoma_bt.planning.path_follower.PathFollower` within the HSR's limits.

Replanning happens when the path ahead crosses a cell the map has since blocked, when the base
touched something, or when the robot made no progress for a while; a bounded number of replans
keeps a hopeless goal from hanging the tree.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from enum import Enum

import numpy as np

from capermoma_bt.planning.navigation import PlanFailure, plan_path_result
from capermoma_bt.planning.path2d import Path2D
from capermoma_bt.planning.path_follower import FollowerConfig, PathFollower
from capermoma_bt.robot.interface import Pose2D


class NavStatus(str, Enum):
    RUNNING = "running"
    ARRIVED = "arrived"
    FAILED = "failed"


@dataclass(frozen=True)
class NavigatorConfig:
    """Parameters of :class:`Navigator`."""

    plan_time_limit: float = 0.25  # OMPL budget per plan, compute seconds
    max_replans: int = 12  # plans after the first before giving up
    stuck_window_s: float = 6.0  # sim seconds without 5 cm of progress -> replan
    stuck_distance: float = 0.05
    max_stuck: int = 3  # stuck replans before failing with "stuck"
    check_horizon: float = 1.5  # metres of path ahead checked against the new grid
    ignore_within: float = 0.15  # fresh inflation right around the robot does not force a replan
    follower: FollowerConfig = FollowerConfig()


@dataclass(frozen=True)
class NavStep:
    status: NavStatus
    command: tuple[float, float, float]
    reason: str | None = None
    replanned: bool = False


class Navigator:
    """Drive to ``goal`` (x, y[, theta]) on a changing grid.

    Args:
        goal: target position; its heading is used when ``final_heading`` is None and the goal is a Pose2D.
        face_point: keep the base's +x pointed at this (x, y) while driving (gaze-friendly approach).
        final_heading: heading to end with (ignored when face_point is given).
        seed: base seed of the planner; each replan uses the next seed, so a run is reproducible.
        position_tolerance: arrival tolerance, metres.
    """

    def __init__(
        self,
        goal: Pose2D | Sequence[float],
        *,
        face_point: Sequence[float] | None = None,
        final_heading: float | None = None,
        seed: int = 0,
        position_tolerance: float = 0.05,
        heading_tolerance: float = 0.08,
        config: NavigatorConfig = NavigatorConfig(),
    ) -> None:
        if isinstance(goal, Pose2D):
            self.goal_xy = np.array([goal.x, goal.y])
            if final_heading is None and face_point is None:
                final_heading = goal.theta
        else:
            self.goal_xy = np.asarray(goal, dtype=float).reshape(-1)[:2]
        self.face_point = None if face_point is None else np.asarray(face_point, dtype=float).reshape(2)
        self.final_heading = final_heading
        self.seed = int(seed)
        fcfg = config.follower
        self.config = NavigatorConfig(
            **{
                **config.__dict__,
                "follower": FollowerConfig(
                    **{**fcfg.__dict__, "pos_tol": position_tolerance, "heading_tol": heading_tolerance}
                ),
            }
        )
        self.path: Path2D | None = None
        self.follower: PathFollower | None = None
        self.plans = 0
        self.stuck_count = 0
        self._progress_ref: tuple[float, np.ndarray] | None = None
        self.last_reason: str | None = None
        #: whether the present path needed the hard grid (robot radius only: a narrow passage)
        self.on_hard_grid = False

    # ------------------------------------------------------------------------------ planning
    def _plan(
        self, pose: Pose2D, blocked: np.ndarray, resolution: float, origin_xy, blocked_hard: np.ndarray | None = None
    ) -> str | None:
        self.plans += 1
        grids = [(blocked, False)] + ([(blocked_hard, True)] if blocked_hard is not None else [])
        reason = PlanFailure.NO_PATH.value
        for grid, hard in grids:
            result = plan_path_result(
                grid,
                resolution,
                origin_xy,
                (pose.x, pose.y),
                self.goal_xy,
                time_limit=self.config.plan_time_limit,
                seed=self.seed + self.plans,
            )
            if result.path is not None:  # result.ok
                self.on_hard_grid = hard
                self.path = result.path
                self.follower = PathFollower(
                    result.path,
                    final_heading=self.final_heading,
                    face_point=self.face_point,
                    config=self.config.follower,
                )
                return None
            reason = result.failure.value if result.failure else PlanFailure.NO_PATH.value
        self.path = self.follower = None
        return reason

    @property
    def remaining(self) -> float:
        """Path length still to go (metres); inf before the first plan."""
        if self.path is None or self.follower is None:
            return math.inf
        return max(self.path.length() - self.follower.progress, 0.0)

    # ------------------------------------------------------------------------------ stepping
    def step(
        self,
        now: float,
        pose: Pose2D,
        blocked: np.ndarray,
        resolution: float,
        origin_xy: Sequence[float],
        dt: float,
        *,
        base_contact: bool = False,
        velocity: Sequence[float] | None = None,
        blocked_hard: np.ndarray | None = None,
    ) -> NavStep:
        """One control period: the command to send and where things stand.

        ``blocked`` is the planning grid (obstacles inflated by robot radius + inflation);
        ``blocked_hard``, when given, is the same inflated by the robot radius alone, used when no
        path exists on ``blocked`` (a doorway narrower than the inflation allows): the inflation is
        a preference, the robot's radius is not.
        """
        stop = (0.0, 0.0, 0.0)
        if self.follower is not None and self.follower.done(pose):
            return NavStep(NavStatus.ARRIVED, stop)
        xy = np.array([pose.x, pose.y])
        replan_reason = None
        if self.follower is None:
            replan_reason = "first plan"
        elif base_contact:
            replan_reason = "contact"
        elif self.follower.blocked_ahead(
            blocked_hard if self.on_hard_grid and blocked_hard is not None else blocked,
            resolution,
            origin_xy,
            horizon=self.config.check_horizon,
            ignore_within=self.config.ignore_within,
        ):
            replan_reason = "blocked ahead"
        else:
            if self._progress_ref is None:
                self._progress_ref = (now, xy)
            elif float(np.linalg.norm(xy - self._progress_ref[1])) > self.config.stuck_distance:
                self._progress_ref = (now, xy)
            elif now - self._progress_ref[0] > self.config.stuck_window_s and self.remaining > 0.1:
                self.stuck_count += 1
                if self.stuck_count > self.config.max_stuck:
                    return self._fail("stuck")
                replan_reason = "stuck"
        replanned = False
        if replan_reason is not None:
            if self.plans > self.config.max_replans:
                return self._fail(f"replan_limit ({self.last_reason or replan_reason})")
            failure = self._plan(pose, blocked, resolution, origin_xy, blocked_hard)
            self._progress_ref = (now, xy)
            replanned = True
            self.last_reason = replan_reason
            if failure is not None:
                return self._fail(failure)
        assert self.follower is not None
        cmd = self.follower.step(pose, velocity, dt)
        if self.follower.done(pose):
            return NavStep(NavStatus.ARRIVED, stop, replanned=replanned)
        return NavStep(NavStatus.RUNNING, cmd, replanned=replanned)

    def _fail(self, reason: str) -> NavStep:
        self.last_reason = reason
        return NavStep(NavStatus.FAILED, (0.0, 0.0, 0.0), reason=reason)
