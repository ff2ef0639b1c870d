"""SimRobot: base limits, contact with walls, joints, gripper, grasp, collision checking, sessions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from capermoma_bt.robot import hsrb_model as hm
from capermoma_bt.robot.interface import Pose2D, Robot
from capermoma_bt.robot.sensing import parse_sensing
from capermoma_bt.sim.session import PHYSICS_DT, open_session

#: What these tests check is the simulator's own controllers, true base pose and contact-based grasp state: the ideal sensing, named (the default is honest).
IDEAL = parse_sensing("ideal")


@pytest.fixture
def room(room_world):
    with open_session(room_world, seed=None, camera_size=(80, 60), depth_noise=False, sensing=IDEAL) as sim:
        yield sim


def test_simrobot_implements_the_protocol(room):
    assert isinstance(room.robot, Robot)


def test_base_velocity_and_acceleration_limits(room):
    r = room.robot
    r.set_base_velocity(1.0, 0.0, 0.0)  # above the limit: clipped
    assert any(e.kind == "clipped" for e in r.events)
    poses, times = [], []
    for _ in range(60):
        room.step(PHYSICS_DT * 2)
        b = r.base_pose()
        poses.append((b.x, b.y))
        times.append(room.now())
    poses = np.array(poses)
    v = np.linalg.norm(np.diff(poses, axis=0), axis=1) / np.diff(times)
    assert v.max() <= hm.BASE_MAX_VEL_XY * 1.025  # one physics step of tracking at the ramp's knee
    a = np.diff(v) / np.diff(times)[1:]
    assert a.max() <= hm.BASE_MAX_ACC_XY * 1.15  # ramped, not a step
    assert v[-1] == pytest.approx(hm.BASE_MAX_VEL_XY, rel=0.03)
    r.set_base_velocity(0.0, 0.0, 5.0)
    t0, th0 = room.now(), r.base_pose().theta
    room.step(1.0)
    turned = abs(math.remainder(r.base_pose().theta - th0, 2 * math.pi))
    assert turned <= hm.BASE_MAX_VEL_THETA * (room.now() - t0) + 1e-3
    assert turned > 1.0


def test_move_base_to_takes_the_limits_time(room):
    r = room.robot
    start = r.base_pose()
    goal = Pose2D(start.x + 0.6, start.y, 0.0)
    t0 = room.now()
    assert room.run_until(lambda: not r.base_moving(), timeout=10.0, dt=0.05)
    r.move_base_to(goal)
    room.run_until(lambda: not r.base_moving(), timeout=10.0, dt=0.05)
    b = r.base_pose()
    assert math.hypot(b.x - goal.x, b.y - goal.y) < 0.01
    assert room.now() - t0 >= 0.6 / hm.BASE_MAX_VEL_XY  # no faster than 0.3 m/s


def test_base_stops_at_a_wall_and_reports_it(room):
    r = room.robot
    r.move_base_to(Pose2D(3.6, 1.5, 0.0))  # the wall's inner face is at x = 3.95
    room.step(0.5)
    r.set_base_velocity(0.3, 0.0, 0.0)  # straight into the wall
    room.run_until(r.base_in_contact, timeout=15.0)
    assert r.base_in_contact()
    room.step(1.0)  # keep pushing: the base must not move on
    x = r.base_pose().x
    assert x + hm.BASE_RADIUS == pytest.approx(3.95, abs=0.01)
    room.step(1.0)
    assert r.base_pose().x == pytest.approx(x, abs=0.002)
    assert [label for _, label in room.world.ground_truth.base_contacts()] == ["wall"]
    assert room.world.ground_truth.base_table_contacts() == 0
    r.clear_base_contact()
    r.set_base_velocity(-0.2, 0.0, 0.0)  # backing off is allowed
    room.step(1.0)
    assert r.base_pose().x < x - 0.1


def test_joint_targets_clipped_and_reported(room):
    r = room.robot
    out = r.command_joints({"arm_lift_joint": 0.9, "head_pan_joint": -5.0})
    assert out == {"arm_lift_joint": 0.69, "head_pan_joint": -3.84}
    assert sum(e.kind == "clipped" for e in r.events) == 2
    with pytest.raises(ValueError):
        r.command_joints({"torso_lift_joint": 0.1})
    with pytest.raises(ValueError):
        r.command_joints({"no_such_joint": 0.1})


def test_joints_move_within_velocity_limits_and_torso_follows(room):
    r = room.robot
    r.command_joints({"arm_lift_joint": 0.4, "head_pan_joint": 1.0, "head_tilt_joint": -0.5})
    t0 = room.now()
    prev = r.joint_positions()
    vmax = {n: 0.0 for n in ("arm_lift_joint", "head_pan_joint", "head_tilt_joint")}
    while r.joints_moving() and room.now() - t0 < 5.0:
        room.step(0.05)
        q = r.joint_positions()
        for n in vmax:
            vmax[n] = max(vmax[n], abs(q[n] - prev[n]) / 0.05)
        prev = q
    q = r.joint_positions()
    assert q["arm_lift_joint"] == pytest.approx(0.4, abs=0.005)
    assert q["torso_lift_joint"] == pytest.approx(0.2, abs=0.005)
    assert q["head_pan_joint"] == pytest.approx(1.0, abs=0.01)
    assert room.now() - t0 >= 0.4 / 0.2  # arm_lift at 0.2 m/s
    for n, v in vmax.items():
        assert v <= hm.joint_spec(n).velocity * 1.05, n


def test_trajectory_follows_waypoints(room):
    r = room.robot
    r.command_trajectory([{"head_pan_joint": 0.5}, {"head_pan_joint": -0.5}, {"head_tilt_joint": -0.3}])
    room.step(0.6)
    assert r.joint_positions()["head_pan_joint"] > 0.3
    room.run_until(lambda: not r.joints_moving(), timeout=5.0)
    q = r.joint_positions()
    assert q["head_pan_joint"] == pytest.approx(-0.5, abs=0.01)
    assert q["head_tilt_joint"] == pytest.approx(-0.3, abs=0.01)


def test_gripper_opens_and_closes_on_nothing(room):
    r = room.robot
    r.open_gripper(0.10)
    room.run_until(lambda: not r.gripper_state().moving, timeout=3.0)
    assert r.gripper_state().width == pytest.approx(0.10, abs=0.003)
    r.open_gripper(0.3)  # beyond the maximum: clipped
    room.run_until(lambda: not r.gripper_state().moving, timeout=3.0)
    assert r.gripper_state().width == pytest.approx(0.135, abs=0.003)
    r.close_gripper()
    room.run_until(lambda: not r.gripper_state().moving, timeout=3.0)
    state = r.gripper_state()
    assert state.width < 0.005 and not state.both_fingers_in_contact


def test_grasp_and_lift_the_apple(grasp_world):
    """End to end: the arm held forward puts the open hand around the apple; close, lift, lifted()."""
    with open_session(grasp_world, seed=None, camera_size=(80, 60), depth_noise=False, sensing=IDEAL) as sim:
        r, gt = sim.robot, sim.world.ground_truth
        r.open_gripper()
        sim.run_until(lambda: not r.gripper_state().moving, timeout=3.0)
        r.command_joints({"arm_lift_joint": 0.1145})  # palm at the apple's height (0.4375 m)
        sim.run_until(lambda: not r.joints_moving(), timeout=3.0)
        assert not gt.lifted()
        r.close_gripper(10.0)
        sim.step(1.5)
        state = r.gripper_state()
        assert state.both_fingers_in_contact and gt.target_body in state.contact_bodies
        assert state.width == pytest.approx(0.075, abs=0.006)  # the apple's diameter
        r.command_joints({"arm_lift_joint": 0.2145})  # lift 10 cm
        sim.run_until(lambda: not r.joints_moving(), timeout=3.0)
        sim.step(0.5)
        assert gt.lifted()
        assert gt.pose("apple")[0][2] - gt.target_start_pose()[0][2] > 0.09
        assert not gt.fell_to_floor("apple")


def test_collision_checker_does_not_disturb_the_simulation(room):
    r = room.robot
    before = r.joint_positions()
    check = r.collision_checker()
    q = dict(before)
    assert check(q)
    assert not check({**q, "odom_x": 3.5, "odom_y": 2.5})  # inside the table
    assert not check({**q, "odom_x": 3.9})  # through the wall
    # the arm folded into the body: self-collision
    assert not check({**q, "arm_flex_joint": -2.6, "wrist_flex_joint": 1.2, "arm_lift_joint": 0.0})
    assert r.joint_positions() == before
    room.step(0.1)
    assert r.base_pose().x == pytest.approx(before["odom_x_joint"], abs=1e-4)


def test_attached_object_is_checked(grasp_world):
    with open_session(grasp_world, seed=None, camera_size=(80, 60), depth_noise=False, sensing=IDEAL) as sim:
        r = sim.robot
        apple = sim.world.target_body
        q = r.joint_positions()
        free = r.collision_checker(ignore_bodies=[apple])
        assert free({**q, "arm_lift_joint": 0.1145, "hand_motor_joint": 1.2})
        held = r.collision_checker(attached_body=apple)
        assert held(q)  # the object rides with the hand; its own contacts with the fingers do not count
        # moving the hand down 0.2 m pushes the attached apple into the table
        assert not held({**q, "arm_lift_joint": 0.05})


def test_two_sessions_do_not_interfere(room_world):
    with (
        open_session(room_world, seed=None, camera_size=(80, 60), sensing=IDEAL) as a,
        open_session(room_world, seed=None, camera_size=(80, 60), sensing=IDEAL) as b,
    ):
        assert a.client != b.client
        a.robot.set_base_velocity(0.3, 0.0, 0.0)
        a.step(1.0)
        assert a.robot.base_pose().x > 1.2
        assert b.robot.base_pose().x == pytest.approx(1.0, abs=1e-4)
        assert b.now() == 0.0 and a.now() == pytest.approx(1.0)


def test_scripted_drive_headless():
    """The short scripted drive: every step done, within the limits' times."""
    from capermoma_bt.sim.scripted_drive import run_scripted_drive

    with open_session("scenario1", seed=0, camera_size=(80, 60), depth_noise=False, sensing=IDEAL) as sim:
        start = sim.robot.base_pose()
        log = {row["step"]: row for row in run_scripted_drive(sim, forward=0.6, turn=math.pi / 2)}
        assert all(row["ok"] for row in log.values())
        assert log["base forward"]["sim_s"] >= 0.6 / hm.BASE_MAX_VEL_XY
        assert log["base turn"]["sim_s"] >= (math.pi / 2) / hm.BASE_MAX_VEL_THETA
        assert log["gripper open"]["width"] == pytest.approx(0.135, abs=0.003)
        assert log["gripper close"]["width"] < 0.005
        end = sim.robot.base_pose()
        moved = math.hypot(end.x - start.x, end.y - start.y)
        assert moved == pytest.approx(0.6, abs=0.01)
        assert math.remainder(end.theta - start.theta - math.pi / 2, 2 * math.pi) == pytest.approx(0.0, abs=0.01)
        assert not sim.robot.base_in_contact()
