"""Ways out of tight spots: MoveToPlacement's blocked goal (stand a few cm off it), StowArm's stuck fold (back off)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from capermoma_bt.planning.tight_spots import BACKOFF_M, MAX_GOAL_SHIFT, backoff_pose, shifted_goal
from capermoma_bt.robot.interface import Pose2D

RES = 0.05
ORIGIN = (0.0, 0.0)


def _grid(blocked_cols: int) -> np.ndarray:
    """A 40 x 40 grid (2 m square) whose first ``blocked_cols`` columns (x < cols * 5 cm) are blocked."""
    grid = np.zeros((40, 40), bool)
    grid[:, :blocked_cols] = True
    return grid


def test_a_free_goal_is_left_alone():
    assert shifted_goal(Pose2D(1.0, 1.0, 0.3), _grid(10), RES, ORIGIN) is None


def test_a_goal_just_inside_the_inflation_moves_to_the_nearest_free_cell_and_keeps_its_heading():
    goal = Pose2D(0.48, 1.02, 2.5)  # cell column 9, blocked; column 10 (x 0.50-0.55) is free
    moved = shifted_goal(goal, _grid(10), RES, ORIGIN)
    assert moved is not None
    assert moved.theta == goal.theta
    assert 0.50 <= moved.x <= 0.55 and abs(moved.y - 1.025) < 1e-9  # the free cell's centre beside it
    assert math.hypot(moved.x - goal.x, moved.y - goal.y) <= MAX_GOAL_SHIFT


def test_a_goal_deep_inside_an_obstacle_is_not_moved_out_of_it():
    # 0.30 m from the nearest free cell: more than the IK's base motion can make up for
    assert shifted_goal(Pose2D(0.20, 1.0, 0.0), _grid(10), RES, ORIGIN) is None
    assert shifted_goal(Pose2D(0.20, 1.0, 0.0), _grid(10), RES, ORIGIN, max_shift=0.40) is not None


def test_off_the_grid_is_blocked_and_the_nearest_cell_on_it_is_taken():
    moved = shifted_goal(Pose2D(-0.02, 1.0, 0.0), _grid(0), RES, ORIGIN)
    assert moved is not None and 0.0 < moved.x < 0.05


def test_the_base_backs_off_behind_itself_when_there_is_room():
    pose = Pose2D(1.0, 1.0, 0.0)  # facing +x
    back = backoff_pose(pose, _grid(0), RES, ORIGIN)
    assert back is not None
    assert (back.x, back.y, back.theta) == (pytest.approx(1.0 - BACKOFF_M), pytest.approx(1.0), 0.0)


def test_a_wall_behind_makes_it_back_off_sideways_and_no_room_at_all_gives_none():
    pose = Pose2D(0.80, 1.0, 0.0)  # facing +x, the blocked band x < 0.70 behind it
    side = backoff_pose(pose, _grid(14), RES, ORIGIN)
    assert side is not None and side.x >= 0.70 and side.theta == 0.0
    assert math.hypot(side.x - pose.x, side.y - pose.y) == pytest.approx(BACKOFF_M)
    boxed = np.ones((40, 40), bool)
    boxed[18:22, 14:18] = False  # a 20 cm pocket around the robot: nowhere to go 20 cm away
    assert backoff_pose(pose, boxed, RES, ORIGIN) is None
