"""MoveToPlacement's way out of ``goal_blocked``: stand on the nearest free cell a few centimetres off."""

from __future__ import annotations

import math

import numpy as np

from capermoma_bt.robot.interface import Pose2D
from capermoma_bt_manipulation_skills.placement import MAX_GOAL_SHIFT, shifted_goal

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
