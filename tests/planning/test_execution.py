"""Joint paths and base motions carried out on the stand-in robot, tick by tick (dt 0.1 s)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from capermoma_bt.mapping.occupancy import OccupancyGrid
from capermoma_bt.planning.execution import (
    BaseDriver,
    BaseMover,
    TrajectoryExecutor,
    scene_checker,
    unwrap_heading,
    whole_body_q,
)
from capermoma_bt.planning.navigator import Navigator, NavStatus
from capermoma_bt.robot import hsrb_model
from capermoma_bt.robot.interface import Pose2D
from capermoma_bt.robot.standin import StandinRobot

DT = 0.1


def _run(tick, robot: StandinRobot, max_s: float):
    """Tick ``tick(now)`` every DT until it returns a non-None, non-False value; (value, seconds)."""
    t0 = robot.now()
    while robot.now() - t0 < max_s:
        out = tick(robot.now())
        if out:
            return out, robot.now() - t0
        robot.step(DT)
    return None, robot.now() - t0


def test_the_executor_brings_arm_and_base_to_the_paths_end_in_about_its_duration() -> None:
    robot = StandinRobot()
    q0 = whole_body_q(robot)
    q1 = {**q0, "arm_lift_joint": 0.3, "arm_flex_joint": -0.8, "odom_x_joint": 0.25}
    executor = TrajectoryExecutor(robot, [q0, q1])
    assert executor.moves_base and executor.duration > 0.0
    done, took = _run(executor.tick, robot, max_s=executor.duration + 5.0)
    assert done, "the executor never finished"
    assert took <= executor.duration + 2.0
    q = robot.joint_positions()
    assert q["arm_lift_joint"] == pytest.approx(0.3, abs=0.01) and q["arm_flex_joint"] == pytest.approx(-0.8, abs=0.01)
    assert robot.base_pose().x == pytest.approx(0.25, abs=0.005)
    for _ in range(20):  # the base was stopped: it stays there
        robot.step(DT)
    assert robot.base_pose().x == pytest.approx(0.25, abs=0.005)


def test_a_slower_executor_takes_longer() -> None:
    q0 = whole_body_q(StandinRobot())
    q1 = {**q0, "arm_flex_joint": -1.0}
    fast = TrajectoryExecutor(StandinRobot(), [q0, q1])
    slow = TrajectoryExecutor(StandinRobot(), [q0, q1], speed_scale=0.2)
    assert not fast.moves_base
    assert slow.duration == pytest.approx(5.0 * fast.duration, rel=0.05)


def _empty_grid() -> OccupancyGrid:
    return OccupancyGrid(resolution=0.05, bounds=(-3.0, -3.0, 3.0, 3.0), grow=False)


def test_the_base_mover_drives_the_far_leg_then_the_tight_leg_to_the_goal() -> None:
    robot = StandinRobot()
    grid = _empty_grid()
    goal = Pose2D(2.0, 0.5, math.pi / 2)
    mover = BaseMover(robot, goal, seed=3)

    def tick(now: float):
        status, reason = mover.tick(now, grid)
        assert status is not NavStatus.FAILED, reason
        return status is NavStatus.ARRIVED

    arrived, _ = _run(tick, robot, max_s=60.0)
    assert arrived and mover.tight
    pose = robot.base_pose()
    assert math.hypot(pose.x - goal.x, pose.y - goal.y) <= 0.012
    assert abs(math.atan2(math.sin(pose.theta - goal.theta), math.cos(pose.theta - goal.theta))) <= 0.025


def test_the_base_driver_commands_the_navigator_and_stops_on_arrival() -> None:
    robot = StandinRobot()
    blocked = np.zeros((120, 120), bool)
    driver = BaseDriver(robot, Navigator(Pose2D(1.0, -0.5, 0.0), seed=1))
    steps = []

    def tick(now: float):
        step = driver.tick(now, blocked, 0.05, (-3.0, -3.0))
        steps.append(step.status)
        return step.status is not NavStatus.RUNNING

    _run(tick, robot, max_s=40.0)
    assert steps[-1] is NavStatus.ARRIVED and len(steps) > 5
    for _ in range(20):  # stopped on arrival: it stays there
        robot.step(DT)
    pose = robot.base_pose()
    assert math.hypot(pose.x - 1.0, pose.y + 0.5) <= 0.05


def test_whole_body_q_clips_the_arm_to_its_limits_and_unwrap_heading_turns_the_short_way() -> None:
    robot = StandinRobot()
    lo, _ = hsrb_model.joint_limits("arm_flex_joint")
    robot._q["arm_flex_joint"] = lo - 0.01  # a joint held at its limit reads a hair past it
    q = whole_body_q(robot)
    assert q["arm_flex_joint"] == lo
    assert {"odom_x_joint", "odom_y_joint", "odom_t_joint"} <= set(q)
    near = {"odom_t_joint": -3.14}
    assert unwrap_heading({"odom_t_joint": 3.12}, near)["odom_t_joint"] == pytest.approx(3.12 - 2 * math.pi)


def test_the_scene_checker_sees_only_base_arm_and_head_joints() -> None:
    seen = []

    class Robot:
        def collision_checker(self, **kwargs):
            def check(q):
                seen.append(dict(q))
                return True

            return check

    check = scene_checker(Robot())
    assert check({"odom_x_joint": 1.0, "arm_lift_joint": 0.1, "hand_motor_joint": 0.0})
    assert seen == [{"odom_x_joint": 1.0, "arm_lift_joint": 0.1}]
