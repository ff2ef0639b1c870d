"""Getting the base out of tight spots on the planning grid: a blocked goal moved a little, a back-off.

Pure functions of the robot's own planning grid (``blocked``: True where the base may not stand),
used by the manipulation skills when a floor object lies by a wall or furniture (docs/faults.md).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from capermoma_bt.planning.path2d import GridChecker
from capermoma_bt.robot.interface import Pose2D

#: How far (m) MoveToPlacement may shift a goal that the map has blocked since it was planned.
MAX_GOAL_SHIFT = 0.10


def shifted_goal(
    goal: Pose2D, blocked: np.ndarray, resolution: float, origin_xy: Sequence[float], max_shift: float = MAX_GOAL_SHIFT
) -> Pose2D | None:
    """The free pose nearest to ``goal`` within ``max_shift`` on the planning grid ``blocked`` (same heading).

    A base placement lies a few centimetres outside the body's inflation around what the map holds;
    an object on the floor is itself an obstacle there, and the map's cells at its rim come and go
    with the view, so a placement that was free when it was planned can lie in a blocked cell a tick
    later (``goal_blocked``). The grasp's whole-body IK may move the base by ~0.1 m, so standing a few
    centimetres off still reaches it. None when the goal is free already or no free cell is that near.
    """
    checker = GridChecker(blocked, resolution, origin_xy)
    if checker.free_point(goal.x, goal.y):
        return None
    free = checker.nearest_free(np.array([goal.x, goal.y]), max_shift)
    if free is None:
        return None
    return Pose2D(float(free[0]), float(free[1]), goal.theta)


#: How far the base backs off when the arm cannot fold where it stands (m), and the directions it
#: tries, relative to its heading (back first: the hand reached forward, under or beside furniture).
BACKOFF_M = 0.20
BACKOFF_DIRECTIONS = (math.pi, 0.75 * math.pi, -0.75 * math.pi, 0.5 * math.pi, -0.5 * math.pi)


def backoff_pose(
    pose: Pose2D, blocked: np.ndarray, resolution: float, origin_xy: Sequence[float], distance: float = BACKOFF_M
) -> Pose2D | None:
    """Where the base can back off to, ``distance`` away with the same heading, on the planning grid.

    The first of :data:`BACKOFF_DIRECTIONS` whose straight way there stays in free cells of
    ``blocked`` (the start cell excepted: the body stands where it stands); None when none does.
    """
    checker = GridChecker(blocked, resolution, origin_xy)
    start = np.array([pose.x, pose.y])
    for rel in BACKOFF_DIRECTIONS:
        a = pose.theta + rel
        direction = np.array([math.cos(a), math.sin(a)])
        end = start + distance * direction
        first = start + min(resolution, distance) * direction
        if checker.free_point(*end) and checker.segment_free(first, end):
            return Pose2D(float(end[0]), float(end[1]), pose.theta)
    return None
