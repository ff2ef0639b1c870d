"""The oracle's lower bound: times from path lengths, headings and joint distances at the HSR's limits."""

import math
from dataclasses import dataclass

import numpy as np
import pytest

from capermoma_bt.experiments.oracle import (
    OracleCandidate,
    arm_motion_time,
    base_motion_time,
    lift_time,
    oracle_lower_bound,
    trapezoid_time,
    wrap_angle,
)


def test_trapezoid_and_triangle_profiles():
    # 3 m at 0.3 m/s and 3 m/s^2: 0.1 s to accelerate, 0.1 s to stop, 0.015 m each: 10 s + 0.1 s
    assert trapezoid_time(3.0, 0.3, 3.0) == pytest.approx(10.1)
    # 1 cm never reaches 0.3 m/s (that needs 3 cm): a triangle, 2 sqrt(d / a)
    assert trapezoid_time(0.01, 0.3, 3.0) == pytest.approx(2 * math.sqrt(0.01 / 3.0))
    assert trapezoid_time(0.03, 0.3, 3.0) == pytest.approx(0.2)  # the boundary: both formulas agree
    assert trapezoid_time(0.0, 0.3, 3.0) == 0.0
    with pytest.raises(ValueError):
        trapezoid_time(-1.0, 0.3, 3.0)


def test_base_time_adds_the_turn_at_1_5_rad_s():
    turn = (math.pi / 2) / 1.5 + 1.5 / 15.0
    assert base_motion_time(3.0, math.pi / 2) == pytest.approx(10.1 + turn)
    assert base_motion_time(3.0, -3 * math.pi / 2) == pytest.approx(10.1 + turn)  # the short way round
    assert base_motion_time(3.0, math.pi / 2, rotate_while_driving=True) == pytest.approx(10.1)
    assert wrap_angle(3 * math.pi) == pytest.approx(-math.pi)


def test_arm_time_is_the_slowest_joint_at_its_velocity_limit():
    stow = {
        "arm_lift_joint": 0.0,
        "arm_flex_joint": 0.0,
        "arm_roll_joint": -1.57,
        "wrist_flex_joint": -1.57,
        "wrist_roll_joint": 0.0,
    }
    grasp = {
        "arm_lift_joint": 0.3,
        "arm_flex_joint": -math.pi / 2,
        "arm_roll_joint": 0.0,
        "wrist_flex_joint": -1.57,
        "wrist_roll_joint": 0.0,
    }
    # lift 0.3 m at 0.2 m/s = 1.5 s; flex pi/2 at 1.2 rad/s = 1.309 s; roll 1.57 at 2.0 = 0.785 s
    assert arm_motion_time(stow, grasp) == pytest.approx(1.5)
    grasp_low = {**grasp, "arm_lift_joint": 0.05}
    assert arm_motion_time(stow, grasp_low) == pytest.approx((math.pi / 2) / 1.2)
    assert lift_time(0.05) == pytest.approx(0.25)
    with pytest.raises(KeyError):
        arm_motion_time({"elbow": 0.0}, {"elbow": 1.0})


@dataclass
class FakePath:
    points: np.ndarray
    length: float


def test_oracle_takes_the_fastest_reachable_candidate_and_calls_the_planner_with_the_grid():
    grid = np.zeros((10, 10), dtype=bool)
    calls = []

    def plan_path(blocked, resolution, origin_xy, start_xy, goal_xy):
        calls.append((blocked is grid, resolution, origin_xy, start_xy, goal_xy))
        if goal_xy == (9.0, 9.0):
            return None  # unreachable
        length = abs(goal_xy[0] - start_xy[0]) + abs(goal_xy[1] - start_xy[1])  # an L-shaped path
        return FakePath(np.array([start_xy, (goal_xy[0], start_xy[1]), goal_xy]), length)

    stow = {"arm_lift_joint": 0.0, "arm_flex_joint": 0.0}
    near = OracleCandidate((2.0, 1.0, math.pi / 2), {"arm_lift_joint": 0.3, "arm_flex_joint": -1.2})
    far = OracleCandidate((4.0, 0.0, 0.0), {"arm_lift_joint": 0.0, "arm_flex_joint": 0.0})
    blocked_goal = OracleCandidate((9.0, 9.0, 0.0), {})
    bound = oracle_lower_bound(
        blocked=grid,
        resolution=0.05,
        origin_xy=(-1.0, -1.0),
        start_pose=(0.0, 0.0, 0.0),
        candidates=[far, near, blocked_goal],
        stow_q=stow,
        plan_path=plan_path,
    )
    assert calls[0] == (True, 0.05, (-1.0, -1.0), (0.0, 0.0), (4.0, 0.0))
    assert len(calls) == 3
    # near: 3 m path (10.1 s) + quarter turn + arm 1.5 s (lift 0.3 m) + lift 5 cm 0.25 s = 12.9972 s
    # far: 4 m path 13.4333 s, no turn, no arm motion, + 0.25 s = 13.6833 s
    assert bound.candidate == near
    assert bound.path_length_m == 3.0
    assert bound.total_s == pytest.approx(10.1 + (math.pi / 2) / 1.5 + 0.1 + 1.5 + 0.25)
    assert bound.to_metrics()["oracle_lower_bound_s"] == bound.total_s
    assert (
        oracle_lower_bound(
            blocked=grid,
            resolution=0.05,
            origin_xy=(0, 0),
            start_pose=(0, 0, 0),
            candidates=[blocked_goal],
            stow_q=stow,
            plan_path=plan_path,
        )
        is None
    )
