"""The HSR's body in one PyBullet client: the model loaded, its joint and link indices, and its motors.

:class:`HsrBody` loads the URDF of :mod:`capermoma_bt.sim.hsrb`, turns PyBullet's default velocity
motors off, gives the finger pads their friction, couples the fingers with a gear constraint, and
sets the position motors that track the setpoints of the controllers of
:class:`capermoma_bt.sim.robot.SimRobot` (base, arm and head, gripper).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pybullet as p

from capermoma_bt.robot import hsrb_model as hm
from capermoma_bt.sim import hsrb
from capermoma_bt.sim.joint_control import COMMANDABLE

_POSITION_GAIN = 0.3
_VELOCITY_GAIN = 1.0
_BASE_POSITION_GAIN = 1.0  # stiff tracking: a lagging base would catch up faster than 0.3 m/s
_BASE_FORCE = 3000.0
_BASE_TORQUE = 1000.0
_DISTAL_TORQUE = 3.0  # Nm: keeps the pads parallel
_FINGER_GEAR_TORQUE = 100.0  # Nm: the linkage that keeps the fingers symmetric is far stiffer than the squeeze


class HsrBody:
    """The loaded model and its motors.

    Args:
        client: the PyBullet client id.

    Attributes:
        body: the robot's body id.
        joint: joint name -> index.
        link: link name -> index (``odom``, the root, is -1).
        limits: joint name -> (lower, upper, velocity, effort).
        finger_links: (proximal, distal) link indices of the left and of the right finger.
    """

    def __init__(self, client: int) -> None:
        self._client = client
        # the targets last sent to the base, arm/head and finger motors
        self._sent_base: tuple[float, ...] | None = None
        self._sent_arm: list[float] | None = None
        self._sent_grip: tuple[float, float] | None = None
        self.body = p.loadURDF(
            str(hsrb.urdf_path()),
            useFixedBase=True,
            flags=p.URDF_USE_INERTIA_FROM_FILE | p.URDF_USE_IMPLICIT_CYLINDER,
            physicsClientId=client,
        )
        self.joint: dict[str, int] = {}
        self.link: dict[str, int] = {"odom": -1}
        self.limits: dict[str, tuple[float, float, float, float]] = {}  # lower, upper, velocity, effort
        for j in range(p.getNumJoints(self.body, physicsClientId=client)):
            info = p.getJointInfo(self.body, j, physicsClientId=client)
            name, link = info[1].decode(), info[12].decode()
            self.joint[name] = j
            self.link[link] = j
            self.limits[name] = (info[8], info[9], info[11], info[10])
            # no default velocity motors: every moving joint gets our own controller
            p.setJointMotorControl2(self.body, j, p.VELOCITY_CONTROL, force=0.0, physicsClientId=client)
        self.finger_links = (
            (self.link["hand_l_proximal_link"], self.link["hand_l_distal_link"]),
            (self.link["hand_r_proximal_link"], self.link["hand_r_distal_link"]),
        )
        for link in (self.link["hand_l_distal_link"], self.link["hand_r_distal_link"]):
            p.changeDynamics(
                self.body,
                link,
                lateralFriction=hsrb.PAD_LATERAL_FRICTION,
                spinningFriction=hsrb.PAD_SPINNING_FRICTION,
                rollingFriction=hsrb.PAD_ROLLING_FRICTION,
                physicsClientId=client,
            )
        # The real hand drives both fingers from one motor through a linkage: they stay symmetric about
        # the palm. Two independently torque-limited fingers would not; an object between them would
        # drift sideways to wherever the two equal squeezes happen to balance, off the palm's centre
        # line, and work its way out while the base drives. A gear constraint couples the proximal
        # joints (ratio -1: the same angle on both; the axes are mirrored in the URDF).
        self.finger_gear = p.createConstraint(
            self.body,
            self.link["hand_l_proximal_link"],
            self.body,
            self.link["hand_r_proximal_link"],
            jointType=p.JOINT_GEAR,
            jointAxis=[1, 0, 0],
            parentFramePosition=[0, 0, 0],
            childFramePosition=[0, 0, 0],
            physicsClientId=client,
        )
        p.changeConstraint(
            self.finger_gear, gearRatio=-1.0, maxForce=_FINGER_GEAR_TORQUE, erp=0.2, physicsClientId=client
        )

    def set_base_motors(self, pose: Sequence[float] | np.ndarray, vel: Sequence[float]) -> None:
        """Track the base setpoint ``pose`` (x, y, theta) at world-frame velocity ``vel`` on the virtual joints.

        A motor keeps its targets until they are set again, so the same targets as last time are not
        sent again (at rest they do not change; the physics is the same either way).
        """
        targets = tuple(float(v) for v in pose[:3]) + tuple(float(v) for v in vel[:3])
        if targets == self._sent_base:
            return
        self._sent_base = targets
        for k, name in enumerate(hm.BASE_JOINTS):
            p.setJointMotorControl2(
                self.body,
                self.joint[name],
                p.POSITION_CONTROL,
                targetPosition=float(pose[k]),
                targetVelocity=float(vel[k]),
                positionGain=_BASE_POSITION_GAIN,
                velocityGain=_VELOCITY_GAIN,
                force=_BASE_TORQUE if k == 2 else _BASE_FORCE,
                physicsClientId=self._client,
            )

    def apply_motors(self, setpoint: Mapping[str, float], grip_setpoint: float, grip_torque: float) -> None:
        """Track the arm and head ``setpoint`` (torso = 0.5 x arm_lift) and the gripper's, squeezing with ``grip_torque``."""
        cid = self._client
        names = list(COMMANDABLE) + ["torso_lift_joint"]
        targets = [setpoint[n] for n in COMMANDABLE] + [hm.TORSO_RATIO * setpoint["arm_lift_joint"]]
        if targets != self._sent_arm:  # as for the base: unchanged targets are not sent again
            self._sent_arm = targets
            p.setJointMotorControlArray(
                self.body,
                [self.joint[n] for n in names],
                p.POSITION_CONTROL,
                targetPositions=targets,
                forces=[self.limits[n][3] for n in names],
                positionGains=[_POSITION_GAIN] * len(names),
                velocityGains=[_VELOCITY_GAIN] * len(names),
                physicsClientId=cid,
            )
        lj, rj = self.joint["hand_l_proximal_joint"], self.joint["hand_r_proximal_joint"]
        if (grip_setpoint, grip_torque) != self._sent_grip:
            self._sent_grip = (grip_setpoint, grip_torque)
            p.setJointMotorControlArray(
                self.body,
                [lj, rj],
                p.POSITION_CONTROL,
                targetPositions=[grip_setpoint] * 2,
                forces=[grip_torque] * 2,
                positionGains=[_POSITION_GAIN] * 2,
                velocityGains=[_VELOCITY_GAIN] * 2,
                physicsClientId=cid,
            )
        ql, qr = (s[0] for s in p.getJointStates(self.body, [lj, rj], physicsClientId=cid))
        p.setJointMotorControlArray(
            self.body,
            [self.joint["hand_l_distal_joint"], self.joint["hand_r_distal_joint"], self.joint["hand_motor_joint"]],
            p.POSITION_CONTROL,
            targetPositions=[-ql, -qr, 0.5 * (ql + qr)],
            forces=[_DISTAL_TORQUE, _DISTAL_TORQUE, 1.0],
            physicsClientId=cid,
        )
