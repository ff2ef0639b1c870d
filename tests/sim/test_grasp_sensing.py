"""The grasp_sensing and arm_accel realism steps in the simulator: the wrist sensor, the hand, the arm.

The wrist F/T sensor must read the held apple's weight (0.15 kg: 1.47 N) once it is lifted, with
the sensor zeroed with the hand empty; closing on nothing must read as missed from the hand's width
and effort; contact ids must not reach the robot's user with the step on, and must without it.
"""

from __future__ import annotations

import numpy as np
import pybullet as p
import pytest

from capermoma_bt.grasping.grasp_state import GraspVerdict, after_closing, after_lift
from capermoma_bt.planning.profiles import ACCELERATION_LIMITS
from capermoma_bt.robot import hsrb_model
from capermoma_bt.robot.sensing import parse_sensing
from capermoma_bt.sim.session import open_session
from capermoma_bt.sim.wrist_sensor import WristSensor

APPLE_WEIGHT = 0.15 * 9.81


def _open(world, spec: str, seed: int | None = 3):
    return open_session(world, seed=seed, camera_size=(80, 60), depth_noise=False, sensing=parse_sensing(spec))


def _load(robot) -> float:
    return float(robot.wrist_wrench().force_map()[2])


def _hand_around_apple(sim) -> None:
    """Open the hand and lower it around the apple, until the arm and the fingers stop."""
    r = sim.robot
    r.open_gripper()
    r.command_joints({"arm_lift_joint": 0.1145})  # the open hand around the apple
    sim.run_until(lambda: not r.joints_moving() and not r.gripper_state().moving, timeout=3.0)


def _close_on_apple(sim) -> None:
    """The hand around the apple, then squeezed with 12 N for 1.5 s."""
    _hand_around_apple(sim)
    sim.robot.close_gripper(12.0)
    sim.step(1.5)


def test_the_wrist_sensor_reads_the_apples_weight_on_lift(grasp_world):
    with _open(grasp_world, "grasp_sensing") as sim:
        r = sim.robot
        _hand_around_apple(sim)
        sim.step(0.5)
        r.reset_wrist_wrench()
        sim.step(0.1)
        assert abs(_load(r)) < 0.3  # zeroed: the bias is gone, the hand's weight compensated
        r.close_gripper(12.0)
        sim.step(1.5)
        state = r.gripper_state()
        assert state.contact_bodies == () and not state.both_fingers_in_contact  # no contact ids
        assert state.effort == pytest.approx(state.effort_limit, rel=0.05)  # stalled on the apple
        assert after_closing(state.width, state.effort, state.effort_limit) is GraspVerdict.HELD
        r.command_joints({"arm_lift_joint": 0.2145})
        sim.run_until(lambda: not r.joints_moving(), timeout=3.0)
        sim.step(0.5)
        loads = []
        for _ in range(20):
            sim.step(0.05)
            loads.append(_load(r))
        assert np.mean(loads) == pytest.approx(APPLE_WEIGHT, abs=0.2)
        assert np.std(loads) < 0.15
        assert after_lift(r.gripper_state().width, np.mean(loads)) is GraspVerdict.HELD
        assert sim.world.ground_truth.lifted()
        # let go: the weight leaves the wrist
        r.open_gripper()
        sim.step(1.5)
        assert abs(_load(r)) < 0.3


def test_closing_on_nothing_reads_missed(room_world):
    with _open(room_world, "grasp_sensing") as sim:
        r = sim.robot
        r.close_gripper(12.0)
        sim.run_until(lambda: not r.gripper_state().moving, timeout=3.0)
        state = r.gripper_state()
        assert after_closing(state.width, state.effort, state.effort_limit) is GraspVerdict.MISSED


def test_without_the_step_the_contact_ids_stay_and_there_is_no_wrist_sensor(grasp_world):
    with _open(grasp_world, "ideal") as sim:
        r = sim.robot
        _close_on_apple(sim)
        state = r.gripper_state()
        assert state.both_fingers_in_contact and sim.world.target_body in state.contact_bodies
        with pytest.raises(RuntimeError, match="grasp_sensing"):
            r.wrist_wrench()


def test_the_held_object_is_carried_by_the_checker_without_a_body_id(grasp_world):
    with _open(grasp_world, "grasp_sensing") as sim:
        r = sim.robot
        _close_on_apple(sim)
        q = r.joint_positions()
        held = r.collision_checker(attached_body="held")
        assert held(q)
        assert not held({**q, "arm_lift_joint": 0.05})  # pushes the held apple into the table


def test_arm_legs_obey_the_acceleration_limits_and_end_at_rest(room_world):
    with _open(room_world, "arm_accel", seed=None) as sim:
        r = sim.robot
        names = ("arm_lift_joint", "arm_flex_joint")
        r.command_joints({"arm_lift_joint": 0.2, "arm_flex_joint": -1.0})
        q = []
        t0 = sim.now()
        while r.joints_moving() and sim.now() - t0 < 5.0:
            sim.step(1.0 / 240.0)
            q.append([r.joint_positions()[n] for n in names])
        took = sim.now() - t0
        q = np.array(q)
        # 0.2 m of lift at 0.2 m/s and 0.4 m/s^2: 1.5 s (at full velocity from the start: 1.0 s)
        assert took == pytest.approx(1.5, abs=0.15)
        assert q[-1] == pytest.approx([0.2, -1.0], abs=0.01)
        v = np.diff(q, axis=0) * 240.0
        assert np.all(np.abs(v[:, 0]) <= hsrb_model.joint_spec("arm_lift_joint").velocity * 1.1)
        # the tracked joints accelerate about as the setpoints do (smoothed over 50 ms)
        v_smooth = np.array([np.convolve(v[:, k], np.ones(12) / 12, mode="valid") for k in range(2)]).T
        a = np.diff(v_smooth, axis=0) * 240.0
        assert np.abs(a[:, 1]).max() < 1.5 * ACCELERATION_LIMITS["arm_flex_joint"]
        assert np.abs(v[-5:]).max() < 0.05  # at rest at the end


@pytest.mark.parametrize("object_first", [True, False])
def test_the_contact_force_on_the_hand_does_not_depend_on_which_body_bullet_lists_first(object_first):
    """A box resting by friction on a tilted 'hand' plate: the hand carries the box's weight, straight down.

    Whether Bullet's contact manifold lists the box or the hand first depends on the bodies' order;
    a body-filtered contact query flips the normal of a swapped manifold but not its friction
    directions, which read the held weight as tilted, or as minus the weight (issue 13's mustard bottle).
    """
    cid = p.connect(p.DIRECT)
    try:
        p.setGravity(0, 0, -9.81, physicsClientId=cid)
        tilt = p.getQuaternionFromEuler([0.3, 0.0, 0.0])
        normal = np.array(p.getMatrixFromQuaternion(tilt)).reshape(3, 3)[:, 2]

        def hand() -> int:
            plate = p.createCollisionShape(p.GEOM_BOX, halfExtents=[0.3, 0.3, 0.02], physicsClientId=cid)
            return p.createMultiBody(
                baseMass=0.0,
                basePosition=[0, 0, 0],
                linkMasses=[0.5],
                linkCollisionShapeIndices=[plate],
                linkVisualShapeIndices=[-1],
                linkPositions=[[0, 0, 0]],
                linkOrientations=[tilt],
                linkInertialFramePositions=[[0, 0, 0]],
                linkInertialFrameOrientations=[[0, 0, 0, 1]],
                linkParentIndices=[0],
                linkJointTypes=[p.JOINT_FIXED],
                linkJointAxis=[[0, 0, 1]],
                physicsClientId=cid,
            )

        def box() -> int:
            shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=[0.05, 0.05, 0.05], physicsClientId=cid)
            return p.createMultiBody(
                baseMass=0.4,
                baseCollisionShapeIndex=shape,
                basePosition=list(normal * 0.0705),
                baseOrientation=tilt,
                physicsClientId=cid,
            )

        if object_first:
            obj, robot = box(), hand()
        else:
            robot, obj = hand(), box()
        p.changeDynamics(obj, -1, lateralFriction=1.0, physicsClientId=cid)
        p.changeDynamics(robot, 0, lateralFriction=1.0, physicsClientId=cid)
        sensor = WristSensor(cid, robot, 0, [0], np.random.default_rng(0), dt=1.0 / 240.0)
        for _ in range(480):
            p.stepSimulation(physicsClientId=cid)
        force, _moment = sensor._contact_wrench(np.zeros(3))
        np.testing.assert_allclose(force, [0.0, 0.0, -0.4 * 9.81], atol=0.02)
    finally:
        p.disconnect(cid)
