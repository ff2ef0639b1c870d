"""The stand-in robot: kinematics within the HSR's limits, sensors by geometry, determinism."""

from __future__ import annotations

import math

import numpy as np
import pytest

from capermoma_bt.framework.clock import Simulation
from capermoma_bt.robot import hsrb_model as hsr
from capermoma_bt.robot.interface import Pose2D, Robot
from capermoma_bt.robot.standin import GRIPPER_WIDTH_SPEED, StandinRobot


def steps(robot: StandinRobot, seconds: float, dt: float = 0.1) -> None:
    for _ in range(int(round(seconds / dt))):
        robot.step(dt)


def test_is_a_robot_and_a_simulation():
    robot = StandinRobot()
    assert isinstance(robot, Robot) and isinstance(robot, Simulation)


def test_forward_kinematics_matches_the_urdf_reference_poses():
    robot = StandinRobot()
    np.testing.assert_allclose(robot.link_pose("hand_palm_link")[:3, 3], [0.158, 0.078, 0.8255], atol=1e-4)
    np.testing.assert_allclose(robot.link_pose("head_rgbd_sensor_link")[:3, 3], [-0.060, 0.022, 0.967], atol=1e-3)
    robot.command_joints({"arm_flex_joint": -math.pi / 2, "wrist_flex_joint": -math.pi / 2})
    steps(robot, 2.0)
    np.testing.assert_allclose(robot.link_pose("hand_palm_link")[:3, 3], [0.474, 0.078, 0.1945], atol=1e-4)


def test_base_respects_velocity_and_acceleration_limits():
    robot = StandinRobot()
    robot.set_base_velocity(5.0, 0.0, 0.0)
    robot.step(0.05)
    assert robot.base_velocity()[0] == pytest.approx(hsr.BASE_MAX_ACC_XY * 0.05)  # ramped
    steps(robot, 1.0)
    assert robot.base_velocity()[0] == pytest.approx(hsr.BASE_MAX_VEL_XY)  # clipped
    x0 = robot.base_pose().x
    steps(robot, 1.0)
    assert robot.base_pose().x - x0 == pytest.approx(0.3)


def test_base_moves_in_its_own_frame_and_stops_at_walls():
    robot = StandinRobot(room_size=2.0, start=Pose2D(0.0, 0.0, math.pi / 2))
    robot.set_base_velocity(0.3, 0.0, 0.0)  # forward = +y in the map
    steps(robot, 10.0)
    pose = robot.base_pose()
    assert pose.x == pytest.approx(0.0, abs=1e-9)
    assert pose.y == pytest.approx(1.0 - hsr.BASE_RADIUS)
    assert robot.base_in_contact()
    robot.clear_base_contact()
    assert not robot.base_in_contact()


def test_joints_move_at_their_velocity_limits_and_torso_follows():
    robot = StandinRobot()
    clipped = robot.command_joints({"arm_lift_joint": 5.0})
    assert clipped == {"arm_lift_joint": 0.69}
    steps(robot, 1.0)
    q = robot.joint_positions()
    assert q["arm_lift_joint"] == pytest.approx(0.2)  # 0.2 m/s
    assert q["torso_lift_joint"] == pytest.approx(0.1)
    assert robot.joints_moving()
    steps(robot, 3.0)
    assert not robot.joints_moving() and robot.joint_positions()["arm_lift_joint"] == pytest.approx(0.69)
    with pytest.raises(KeyError, match="not a commandable joint"):
        robot.command_joints({"torso_lift_joint": 0.1})


def test_trajectory_visits_waypoints_in_order():
    robot = StandinRobot()
    robot.command_trajectory([{"head_pan_joint": 0.5}, {"head_pan_joint": -0.5}])
    steps(robot, 0.5)
    assert robot.joint_positions()["head_pan_joint"] == pytest.approx(0.5)
    steps(robot, 1.1)
    assert robot.joint_positions()["head_pan_joint"] == pytest.approx(-0.5)
    assert not robot.joints_moving()


def test_gripper_width_moves_at_the_hand_rate():
    robot = StandinRobot()
    robot.close_gripper()
    robot.step(0.5)
    state = robot.gripper_state()
    assert state.width == pytest.approx(hsr.GRIPPER_MAX_OPENING - 0.5 * GRIPPER_WIDTH_SPEED) and state.moving
    steps(robot, 2.0)
    assert robot.gripper_state().width == 0.0 and not robot.gripper_state().moving


def test_laser_ranges_to_the_walls():
    robot = StandinRobot(room_size=6.0)
    scan = robot.laser_scan()
    assert len(scan.ranges) == 1081
    ahead = scan.ranges[540]  # angle 0: straight ahead, from the laser 0.1675 m in front of the centre
    assert ahead == pytest.approx(3.0 - 0.1675)
    points = scan.points_map()
    assert np.all(np.isclose(np.abs(points).max(axis=1), 3.0))  # every hit lies on a wall


def test_camera_depth_to_the_wall_and_determinism():
    robot = StandinRobot(room_size=6.0, camera_size=(80, 60))
    frame = robot.camera_frame()
    assert frame.depth.shape == (60, 80) and frame.rgb.shape == (60, 80, 3)
    assert frame.depth[30, 40] == pytest.approx(3.0 + 0.059796, abs=2e-3)  # the wall in front of the camera
    assert np.all(frame.segmentation == -1)
    assert robot.camera_frame() is frame  # once per sim time
    other = StandinRobot(room_size=6.0, camera_size=(80, 60)).camera_frame()
    np.testing.assert_array_equal(np.nan_to_num(frame.depth), np.nan_to_num(other.depth))
