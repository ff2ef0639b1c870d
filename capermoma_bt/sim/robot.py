"""The simulated HSR-B: :class:`SimRobot` implements :class:`capermoma_bt.robot.interface.Robot`.

Everything a command asks for is carried out over sim time by controllers that run once per
physics step (:meth:`SimRobot.control_step`, called by :class:`capermoma_bt.sim.session.SimSession`
before each ``stepSimulation``):

* base: a velocity command in the base frame (or a goal, :meth:`SimRobot.move_base_to`) is
  clipped to 0.3 m/s and 1.5 rad/s, ramped by 3.0 m/s^2 and 15 rad/s^2, integrated, and tracked
  by position motors on the virtual joints ``odom_x/y/t_joint``. A contact of ``base_link`` with
  a static body (wall, table) removes the velocity component into it and is reported; the base
  never pushes furniture (which is static) and never passes through it;
* head, arm: synchronised straight lines in joint space at the velocity limits (times a
  speed scale), tracked by position motors; torso = 0.5 x arm_lift;
* gripper: both fingers driven in code (PyBullet ignores mimic tags) toward the commanded
  opening at 1 rad/s, coupled by a gear constraint so that they stay symmetric (one motor drives
  both on the real hand); closing squeezes with a limited force.
"""

from __future__ import annotations

import logging
import math
from collections import deque
from dataclasses import dataclass
from typing import Callable, Mapping, Sequence

import numpy as np
import pybullet as p

from capermoma_bt.robot import hsrb_model as hm
from capermoma_bt.robot.interface import (CameraFrame, CameraIntrinsics, GripperState, LaserScan, Pose2D)
from capermoma_bt.sim import hsrb, sensors

log = logging.getLogger(__name__)

#: The robot's neutral pose at start (arm folded, hand forward and down; the HSR's "go" pose).
NEUTRAL_JOINTS: dict[str, float] = {
    "arm_lift_joint": 0.0, "arm_flex_joint": 0.0, "arm_roll_joint": -math.pi / 2, "wrist_flex_joint": -math.pi / 2,
    "wrist_roll_joint": 0.0, "head_pan_joint": 0.0, "head_tilt_joint": 0.0,
}

#: Joints a skill commands (the torso follows arm_lift; the hand has its own commands).
COMMANDABLE = hm.ARM_JOINTS + hm.HEAD_JOINTS

_POSITION_GAIN = 0.3
_VELOCITY_GAIN = 1.0
_BASE_POSITION_GAIN = 1.0  # stiff tracking: a lagging base would catch up faster than 0.3 m/s
_BASE_FORCE = 3000.0
_BASE_TORQUE = 1000.0
_OPEN_TORQUE = 1.5  # Nm per finger when opening
_DISTAL_TORQUE = 3.0  # Nm: keeps the pads parallel
_FINGER_GEAR_TORQUE = 100.0  # Nm: the linkage that keeps the fingers symmetric is far stiffer than the squeeze
_CLOSED_TARGET = -0.05  # rad: a little beyond touching, so that the pads press on each other or the object


@dataclass
class RobotEvent:
    """Something a person or a metric may want to know: a clipped target, a contact."""

    stamp: float
    kind: str  # clipped | base_contact | gripper
    message: str


class SimRobot:
    """The HSR in one PyBullet client. Built by :func:`capermoma_bt.sim.session.open_session`.

    Args:
        client: the PyBullet client id.
        clock: returns the session's sim time.
        start: the base's start pose in the map frame.
        static_bodies: bodies the base must not push or pass (walls, tables).
        floor: the floor body (contacts with it are not reported).
        labels: body id -> label, for the camera's instance labels.
        camera_size: (width, height) of the head camera.
        depth_noise: add the depth noise model to camera frames.
        rng: the generator for sensor noise.
        physics_dt: the physics step (s).
        start_joints: arm/head joints at start (default :data:`NEUTRAL_JOINTS`).
        laser_rays: number of laser rays over 270 degrees.
    """

    def __init__(self, client: int, clock: Callable[[], float], start: Pose2D, *, static_bodies: Sequence[int],
                 floor: int, labels: Mapping[int, str], camera_size: tuple[int, int] = (320, 240),
                 depth_noise: bool = True, rng: np.random.Generator | None = None, physics_dt: float = 1.0 / 240.0,
                 start_joints: Mapping[str, float] | None = None, laser_rays: int = 541,
                 world_builder: Callable[[int], Mapping[int, int]] | None = None) -> None:
        self._client = client
        self._clock = clock
        self._dt = physics_dt
        self._static = set(static_bodies)
        self._floor = floor
        self._labels = dict(labels)
        self._rng = rng if rng is not None else np.random.default_rng(0)
        self._depth_noise = depth_noise
        self._world_builder = world_builder
        self.events: list[RobotEvent] = []

        self.body = p.loadURDF(str(hsrb.urdf_path()), useFixedBase=True, flags=p.URDF_USE_INERTIA_FROM_FILE | p.URDF_USE_IMPLICIT_CYLINDER,
                               physicsClientId=client)
        self._labels[self.body] = "robot"
        self._joint: dict[str, int] = {}
        self._link: dict[str, int] = {"odom": -1}
        self._limits: dict[str, tuple[float, float, float, float]] = {}  # lower, upper, velocity, effort
        for j in range(p.getNumJoints(self.body, physicsClientId=client)):
            info = p.getJointInfo(self.body, j, physicsClientId=client)
            name, link = info[1].decode(), info[12].decode()
            self._joint[name] = j
            self._link[link] = j
            self._limits[name] = (info[8], info[9], info[11], info[10])
            # no default velocity motors: every moving joint gets our own controller below
            p.setJointMotorControl2(self.body, j, p.VELOCITY_CONTROL, force=0.0, physicsClientId=client)
        self._base_link = self._link["base_link"]
        self._finger_links = ((self._link["hand_l_proximal_link"], self._link["hand_l_distal_link"]),
                              (self._link["hand_r_proximal_link"], self._link["hand_r_distal_link"]))
        for link in (self._link["hand_l_distal_link"], self._link["hand_r_distal_link"]):
            p.changeDynamics(self.body, link, lateralFriction=hsrb.PAD_LATERAL_FRICTION,
                             spinningFriction=hsrb.PAD_SPINNING_FRICTION, rollingFriction=hsrb.PAD_ROLLING_FRICTION,
                             physicsClientId=client)
        # The real hand drives both fingers from one motor through a linkage: they stay symmetric about
        # the palm. Two independently torque-limited fingers would not; an object between them would
        # drift sideways to wherever the two equal squeezes happen to balance, off the palm's centre
        # line, and work its way out while the base drives. A gear constraint couples the proximal
        # joints (ratio -1: the same angle on both; the axes are mirrored in the URDF).
        self._finger_gear = p.createConstraint(
            self.body, self._link["hand_l_proximal_link"], self.body, self._link["hand_r_proximal_link"],
            jointType=p.JOINT_GEAR, jointAxis=[1, 0, 0], parentFramePosition=[0, 0, 0],
            childFramePosition=[0, 0, 0], physicsClientId=client)
        p.changeConstraint(self._finger_gear, gearRatio=-1.0, maxForce=_FINGER_GEAR_TORQUE, erp=0.2,
                           physicsClientId=client)

        # ---- state of the controllers
        self._base_pose = np.array([start.x, start.y, start.theta], float)  # integrated setpoint (map)
        self._base_vel = np.zeros(3)  # current (ramped) velocity, base frame
        self._base_cmd = np.zeros(3)  # commanded velocity, base frame
        self._base_goal: Pose2D | None = None
        self._contact_normals: list[np.ndarray] = []  # unit xy normals pointing from obstacles to the base
        self._contact_bodies: set[int] = set()
        self._contact_flag = False
        self.base_contact_events: list[tuple[float, int]] = []

        q0 = dict(NEUTRAL_JOINTS)
        q0.update(start_joints or {})
        self._setpoint: dict[str, float] = {n: float(q0[n]) for n in COMMANDABLE}
        self._legs: deque[tuple[dict[str, float], float]] = deque()  # (targets, speed scale)
        self._leg: tuple[dict[str, float], dict[str, float], float, float] | None = None  # from, to, t0, duration
        self._t = 0.0  # controller time (s), advanced by control_step

        self._grip_target = hsrb.hand_motor_for_width(0.0)
        self._grip_setpoint = 0.0
        self._grip_torque = _OPEN_TORQUE

        for name, value in (("odom_x_joint", start.x), ("odom_y_joint", start.y), ("odom_t_joint", start.theta)):
            p.resetJointState(self.body, self._joint[name], value, physicsClientId=client)
        for name, value in self._setpoint.items():
            p.resetJointState(self.body, self._joint[name], value, physicsClientId=client)
        p.resetJointState(self.body, self._joint["torso_lift_joint"], hm.TORSO_RATIO * self._setpoint["arm_lift_joint"],
                          physicsClientId=client)
        self._apply_motors()

        # ---- sensors
        self._intr = sensors.xtion_intrinsics(*camera_size)
        self._proj = sensors.projection_matrix(self._intr)
        self._frame_cache: CameraFrame | None = None
        v, u = np.mgrid[0:self._intr.height, 0:self._intr.width].astype(np.float64)
        self._pixel_rays = np.stack([(u - self._intr.cx) / self._intr.fx, (v - self._intr.cy) / self._intr.fy,
                                     np.ones_like(u)], axis=-1).reshape(-1, 3).astype(np.float32)
        self._cullable: list[tuple[int, tuple[float, ...]]] = []
        for body in [floor, *static_bodies]:
            shapes = p.getVisualShapeData(body, physicsClientId=client)
            if len(shapes) == 1:  # one visual on the base: alpha can hide it
                self._cullable.append((body, tuple(shapes[0][7])))
        self._floor_extent = None
        self._floor_rgb = np.array([150, 150, 146], dtype=np.uint8)
        if floor >= 0:
            lo, hi = p.getAABB(floor, physicsClientId=client)
            self._floor_extent = ((lo[0], lo[1]), (hi[0], hi[1]))
            rgba = p.getVisualShapeData(floor, physicsClientId=client)[0][7]
            # TinyRenderer's shade of an upward face under its default light: ~0.95 of the colour
            self._floor_rgb = (np.array(rgba[:3]) * 255.0 * 0.95).round().astype(np.uint8)
        self._scan_cache: LaserScan | None = None
        n = int(laser_rays)
        self._laser_angles = np.linspace(-hsrb.LASER_FOV / 2.0, hsrb.LASER_FOV / 2.0, n)
        self._laser_start = sensors.laser_ray_starts(self._laser_angles, hsrb.LASER_XYZ[0], hm.BASE_RADIUS + 0.003)
        self._checker = None

    # ------------------------------------------------------------------ time
    @property
    def client(self) -> int:
        return self._client

    def now(self) -> float:
        return self._clock()

    # ------------------------------------------------------------------ base
    def base_pose(self) -> Pose2D:
        x, y, t = (p.getJointState(self.body, self._joint[n], physicsClientId=self._client)[0] for n in hm.BASE_JOINTS)
        return Pose2D(float(x), float(y), sensors.wrap_angle(float(t)))

    def base_velocity(self) -> tuple[float, float, float]:
        """The current (ramped) velocity command in the base frame."""
        return tuple(float(v) for v in self._base_vel)  # type: ignore[return-value]

    def set_base_velocity(self, vx: float, vy: float, wz: float) -> None:
        self._base_goal = None
        cmd = np.array([vx, vy, wz], float)
        clipped = self._clip_base(cmd)
        if not np.allclose(cmd, clipped):
            self._event("clipped", f"base velocity ({vx:.3g}, {vy:.3g}, {wz:.3g}) clipped to "
                                   f"({clipped[0]:.3g}, {clipped[1]:.3g}, {clipped[2]:.3g}) (HSR limits)")
        self._base_cmd = clipped

    def stop_base(self) -> None:
        self._base_goal = None
        self._base_cmd = np.zeros(3)

    def move_base_to(self, goal: Pose2D) -> None:
        """Drive straight to ``goal`` (map frame) within the limits; :meth:`base_moving` tells when done.

        A plain point-to-point move for scripts and tests (navigation skills plan paths and send
        velocities): translation and rotation at once, slowing down so as to stop at the goal.
        """
        self._base_goal = goal

    def base_moving(self) -> bool:
        return self._base_goal is not None or bool(np.any(np.abs(self._base_vel) > 1e-6)) or \
            bool(np.any(np.abs(self._base_cmd) > 1e-9))

    def base_in_contact(self) -> bool:
        return self._contact_flag

    def clear_base_contact(self) -> None:
        self._contact_flag = False

    @staticmethod
    def _clip_base(v: np.ndarray) -> np.ndarray:
        out = v.copy()
        speed = math.hypot(out[0], out[1])
        if speed > hm.BASE_MAX_VEL_XY:
            out[:2] *= hm.BASE_MAX_VEL_XY / speed
        out[2] = min(max(out[2], -hm.BASE_MAX_VEL_THETA), hm.BASE_MAX_VEL_THETA)
        return out

    def _goal_velocity(self) -> np.ndarray:
        """Velocity (base frame) toward the goal that can still stop in time."""
        assert self._base_goal is not None
        g = self._base_goal
        x, y, t = self._base_pose
        ex, ey = g.x - x, g.y - y
        et = sensors.wrap_angle(g.theta - t)
        dist = math.hypot(ex, ey)
        if dist < 0.003 and abs(et) < 0.005 and math.hypot(*self._base_vel[:2]) < 0.02:
            self._base_goal = None
            return np.zeros(3)
        # v = sqrt(2 a d) stops exactly at the goal under the acceleration limit; 0.8 leaves margin.
        speed = min(hm.BASE_MAX_VEL_XY, 0.8 * math.sqrt(2.0 * hm.BASE_MAX_ACC_XY * dist), 4.0 * dist)
        wz = math.copysign(min(hm.BASE_MAX_VEL_THETA, 0.8 * math.sqrt(2.0 * hm.BASE_MAX_ACC_THETA * abs(et)),
                               4.0 * abs(et)), et)
        c, s = math.cos(t), math.sin(t)
        vxw, vyw = (ex / dist * speed, ey / dist * speed) if dist > 1e-9 else (0.0, 0.0)
        return np.array([c * vxw + s * vyw, -s * vxw + c * vyw, wz])

    def _base_step(self, dt: float) -> None:
        cmd = self._goal_velocity() if self._base_goal is not None else self._base_cmd
        # ramp toward the command within the acceleration limits
        dv = cmd - self._base_vel
        lin = math.hypot(dv[0], dv[1])
        if lin > hm.BASE_MAX_ACC_XY * dt:
            dv[:2] *= hm.BASE_MAX_ACC_XY * dt / lin
        dv[2] = min(max(dv[2], -hm.BASE_MAX_ACC_THETA * dt), hm.BASE_MAX_ACC_THETA * dt)
        self._base_vel = self._clip_base(self._base_vel + dv)
        t = self._base_pose[2]
        c, s = math.cos(t), math.sin(t)
        vw = np.array([c * self._base_vel[0] - s * self._base_vel[1], s * self._base_vel[0] + c * self._base_vel[1]])
        for n in self._contact_normals:  # no motion into what the base touches
            into = float(vw @ n)
            if into < 0.0:
                vw -= into * n
        if self._contact_normals:
            self._base_vel[:2] = [c * vw[0] + s * vw[1], -s * vw[0] + c * vw[1]]
        self._base_pose += np.array([vw[0], vw[1], self._base_vel[2]]) * dt
        vel = (vw[0], vw[1], self._base_vel[2])
        for k, name in enumerate(hm.BASE_JOINTS):
            p.setJointMotorControl2(self.body, self._joint[name], p.POSITION_CONTROL,
                                    targetPosition=float(self._base_pose[k]), targetVelocity=float(vel[k]),
                                    positionGain=_BASE_POSITION_GAIN, velocityGain=_VELOCITY_GAIN,
                                    force=_BASE_TORQUE if k == 2 else _BASE_FORCE, physicsClientId=self._client)

    def _after_step(self) -> None:
        """Read the base's contacts after a physics step."""
        normals, bodies = [], set()
        for c in p.getContactPoints(bodyA=self.body, linkIndexA=self._base_link, physicsClientId=self._client):
            other = c[2]
            if other == self._floor or other == self.body:
                continue
            bodies.add(other)
            if other in self._static and c[8] < 0.002:
                n = np.array(c[7][:2], float)  # contactNormalOnB points from B (obstacle) to A (robot)
                norm = float(np.linalg.norm(n))
                if norm > 1e-6:
                    normals.append(n / norm)
        new = bodies - self._contact_bodies
        for b in sorted(new):
            self.base_contact_events.append((self.now(), b))
            self._event("base_contact", f"base touched {self._labels.get(b, f'body {b}')} (body {b})")
        if bodies:
            self._contact_flag = True
        if normals and not self._contact_normals:
            # stop pushing: hold where the base is now
            self._base_pose[:2] = [p.getJointState(self.body, self._joint[n], physicsClientId=self._client)[0]
                                   for n in hm.BASE_JOINTS[:2]]
        self._contact_normals = normals
        self._contact_bodies = bodies

    # ------------------------------------------------------------------ joints
    def joint_positions(self) -> dict[str, float]:
        names = list(hm.BASE_JOINTS) + ["torso_lift_joint", *COMMANDABLE, "hand_l_proximal_joint",
                                        "hand_r_proximal_joint"]
        states = p.getJointStates(self.body, [self._joint[n] for n in names], physicsClientId=self._client)
        out = {n: float(s[0]) for n, s in zip(names, states)}
        out["hand_motor_joint"] = 0.5 * (out["hand_l_proximal_joint"] + out["hand_r_proximal_joint"])
        return out

    def joint_velocities(self) -> dict[str, float]:
        names = list(hm.BASE_JOINTS) + ["torso_lift_joint", *COMMANDABLE]
        states = p.getJointStates(self.body, [self._joint[n] for n in names], physicsClientId=self._client)
        return {n: float(s[1]) for n, s in zip(names, states)}

    def _clip_targets(self, targets: Mapping[str, float]) -> dict[str, float]:
        out: dict[str, float] = {}
        for name, value in targets.items():
            if name == "torso_lift_joint":
                raise ValueError("torso_lift_joint follows arm_lift_joint (x 0.5); command arm_lift_joint instead")
            if name not in COMMANDABLE:
                raise ValueError(f"joint {name!r} cannot be commanded here; use one of {', '.join(COMMANDABLE)} "
                                 f"(the base: set_base_velocity; the hand: open_gripper/close_gripper)")
            lo, hi = hm.joint_limits(name)
            clipped = min(max(float(value), lo), hi)
            if clipped != float(value):
                self._event("clipped", f"{name} target {float(value):.4g} outside [{lo:g}, {hi:g}]; "
                                       f"clipped to {clipped:.4g}")
            out[name] = clipped
        return out

    def command_joints(self, targets: Mapping[str, float], speed_scale: float = 1.0) -> dict[str, float]:
        clipped = self._clip_targets(targets)
        self._legs.clear()
        self._leg = None
        self._hold_actual()
        self._legs.append((clipped, self._scale(speed_scale)))
        return clipped

    def command_trajectory(self, waypoints: Sequence[Mapping[str, float]], speed_scale: float = 1.0) -> None:
        legs = [self._clip_targets(w) for w in waypoints]
        self._legs.clear()
        self._leg = None
        self._hold_actual()
        scale = self._scale(speed_scale)
        self._legs.extend((leg, scale) for leg in legs)

    def joints_moving(self) -> bool:
        if self._legs or self._leg is not None:
            return True
        q = self.joint_positions()
        return any(abs(q[n] - self._setpoint[n]) > 0.01 for n in COMMANDABLE)

    def _scale(self, speed_scale: float) -> float:
        if not 0.0 < speed_scale <= 1.0:
            self._event("clipped", f"speed_scale {speed_scale:g} outside (0, 1]; clipped")
        return min(max(float(speed_scale), 0.01), 1.0)

    def _hold_actual(self) -> None:
        """Restart the setpoints from where the joints are (a blocked arm must not jump)."""
        q = self.joint_positions()
        for n in COMMANDABLE:
            if abs(q[n] - self._setpoint[n]) > 0.02:
                self._setpoint[n] = q[n]

    def _joint_step(self, dt: float) -> None:
        if self._leg is None and self._legs:
            targets, scale = self._legs.popleft()
            start = {n: self._setpoint[n] for n in targets}
            duration = max([abs(targets[n] - start[n]) / (hm.joint_spec(n).velocity * scale) for n in targets] + [0.0])
            self._leg = (start, targets, self._t, duration)
        if self._leg is not None:
            start, targets, t0, duration = self._leg
            frac = 1.0 if duration <= 0.0 else min(1.0, (self._t + dt - t0) / duration)
            for n in targets:
                self._setpoint[n] = start[n] + (targets[n] - start[n]) * frac
            if frac >= 1.0:
                self._leg = None

    # ------------------------------------------------------------------ gripper
    def open_gripper(self, width: float = hm.GRIPPER_MAX_OPENING) -> None:
        w = min(max(float(width), 0.0), hm.GRIPPER_MAX_OPENING)
        if w != float(width):
            self._event("clipped", f"gripper width {width:.4g} outside [0, {hm.GRIPPER_MAX_OPENING}]; clipped to {w:.4g}")
        self._grip_target = hsrb.hand_motor_for_width(w)
        self._grip_torque = _OPEN_TORQUE

    def close_gripper(self, force: float = 10.0) -> None:
        f = min(max(float(force), 0.0), 40.0)
        if f != float(force):
            self._event("clipped", f"gripper force {force:.4g} N outside [0, 40]; clipped to {f:.4g}")
        self._grip_target = _CLOSED_TARGET
        # the motor's torque limit sets the squeeze: force at the pads = torque / proximal length
        self._grip_torque = f * hsrb.FINGER_PROXIMAL_LENGTH

    def gripper_state(self) -> GripperState:
        ql, qr = (p.getJointState(self.body, self._joint[n], physicsClientId=self._client)
                  for n in ("hand_l_proximal_joint", "hand_r_proximal_joint"))
        width = max(0.0, hsrb.FINGER_PROXIMAL_LENGTH * (math.sin(ql[0]) + math.sin(qr[0])))
        moving = abs(self._grip_setpoint - self._grip_target) > 1e-3 or max(abs(ql[1]), abs(qr[1])) > 0.02
        touched = [self._finger_contacts(links) for links in self._finger_links]
        both = bool(touched[0] & touched[1])
        return GripperState(width=width, moving=moving, contact_bodies=tuple(sorted(touched[0] | touched[1])),
                            both_fingers_in_contact=both)

    def _finger_contacts(self, links: Sequence[int]) -> set[int]:
        out: set[int] = set()
        for link in links:
            for c in p.getContactPoints(bodyA=self.body, linkIndexA=link, physicsClientId=self._client):
                if c[2] != self.body:
                    out.add(c[2])
        return out

    def _gripper_step(self, dt: float) -> None:
        step = hsrb.HAND_MOTOR_VELOCITY * dt
        d = self._grip_target - self._grip_setpoint
        self._grip_setpoint += min(max(d, -step), step)

    # ------------------------------------------------------------------ motors
    def control_step(self, dt: float) -> None:
        """Advance every controller by ``dt`` and set the motors (call before each physics step)."""
        self._base_step(dt)
        self._joint_step(dt)
        self._gripper_step(dt)
        self._t += dt
        self._apply_motors()

    def after_physics_step(self) -> None:
        """Read what the physics step did (contacts); call after each ``stepSimulation``."""
        self._after_step()

    def _apply_motors(self) -> None:
        cid = self._client
        names = list(COMMANDABLE) + ["torso_lift_joint"]
        targets = [self._setpoint[n] for n in COMMANDABLE] + [hm.TORSO_RATIO * self._setpoint["arm_lift_joint"]]
        p.setJointMotorControlArray(self.body, [self._joint[n] for n in names], p.POSITION_CONTROL,
                                    targetPositions=targets, forces=[self._limits[n][3] for n in names],
                                    positionGains=[_POSITION_GAIN] * len(names),
                                    velocityGains=[_VELOCITY_GAIN] * len(names), physicsClientId=cid)
        lj, rj = self._joint["hand_l_proximal_joint"], self._joint["hand_r_proximal_joint"]
        p.setJointMotorControlArray(self.body, [lj, rj], p.POSITION_CONTROL,
                                    targetPositions=[self._grip_setpoint] * 2, forces=[self._grip_torque] * 2,
                                    positionGains=[_POSITION_GAIN] * 2, velocityGains=[_VELOCITY_GAIN] * 2,
                                    physicsClientId=cid)
        ql, qr = (s[0] for s in p.getJointStates(self.body, [lj, rj], physicsClientId=cid))
        p.setJointMotorControlArray(self.body, [self._joint["hand_l_distal_joint"], self._joint["hand_r_distal_joint"],
                                                self._joint["hand_motor_joint"]], p.POSITION_CONTROL,
                                    targetPositions=[-ql, -qr, 0.5 * (ql + qr)],
                                    forces=[_DISTAL_TORQUE, _DISTAL_TORQUE, 1.0], physicsClientId=cid)

    # ------------------------------------------------------------------ sensors
    def camera_intrinsics(self) -> CameraIntrinsics:
        return self._intr

    def camera_frame(self) -> CameraFrame:
        stamp = self.now()
        if self._frame_cache is not None and self._frame_cache.stamp == stamp:
            return self._frame_cache
        T = self.link_pose("head_rgbd_sensor_link")
        w, h = self._intr.width, self._intr.height
        hidden = self._cull_for_camera(T)
        try:
            _, _, rgba, zbuf, seg = p.getCameraImage(w, h, sensors.view_matrix(T), self._proj, shadow=0,
                                                     renderer=p.ER_TINY_RENDERER, physicsClientId=self._client)
        finally:
            for body, rgba_before in hidden:
                p.changeVisualShape(body, -1, rgbaColor=rgba_before, physicsClientId=self._client)
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(h, w, 4)[:, :, :3].copy()
        depth = sensors.linearize_depth(np.asarray(zbuf).reshape(h, w))
        segmentation = np.asarray(seg, dtype=np.int32).reshape(h, w)
        self._floor_pixels(T, rgb, depth, segmentation)
        if self._depth_noise:
            depth = sensors.apply_depth_noise(depth, self._rng)
        depth = sensors.mask_depth_range(depth, self._intr)
        ids = np.flatnonzero(np.bincount(segmentation.reshape(-1) + 1)) - 1
        labels = {int(i): self._labels[int(i)] for i in ids if int(i) in self._labels}
        self._frame_cache = CameraFrame(stamp, rgb, depth, segmentation, self._intr, T, labels)
        return self._frame_cache

    def _cull_for_camera(self, T_map_cam: np.ndarray) -> list[tuple[int, list[float]]]:
        """Hide (alpha 0) the floor and the static bodies the camera cannot see; return what to restore.

        TinyRenderer spends a full-screen pass on every triangle that crosses the camera's plane,
        so big boxes beside or behind the camera (the floor, walls) cost more than the whole rest
        of the scene. The floor is drawn exactly by :meth:`_floor_pixels` instead, and bodies
        wholly behind or beside the view are skipped; the image is the same.
        """
        T_cam_map = np.linalg.inv(T_map_cam)
        tx = (self._intr.width / 2.0 + 2.0) / self._intr.fx
        ty = (self._intr.height / 2.0 + 2.0) / self._intr.fy
        hidden = []
        for body, rgba in self._cullable:
            if body != self._floor:
                lo, hi = p.getAABB(body, physicsClientId=self._client)
                corners = np.array([[x, y, z, 1.0] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
                c = (T_cam_map @ corners.T)[:3]
                z = c[2]
                visible = not (np.all(z < sensors.RENDER_NEAR) or np.all(c[0] > tx * np.abs(z) + 1e-9) and np.all(z > 0)
                               or np.all(c[0] < -tx * np.abs(z)) and np.all(z > 0)
                               or np.all(c[1] > ty * np.abs(z)) and np.all(z > 0)
                               or np.all(c[1] < -ty * np.abs(z)) and np.all(z > 0))
                if visible:
                    continue
            p.changeVisualShape(body, -1, rgbaColor=[rgba[0], rgba[1], rgba[2], 0.0], physicsClientId=self._client)
            hidden.append((body, list(rgba)))
        return hidden

    def _floor_pixels(self, T_map_cam: np.ndarray, rgb: np.ndarray, depth: np.ndarray, seg: np.ndarray) -> None:
        """Ray-cast the floor plane (z = 0) into the pixels where nothing else was drawn."""
        if self._floor_extent is None:
            return
        R, o = T_map_cam[:3, :3].astype(np.float32), T_map_cam[:3, 3]
        rays = self._pixel_rays  # (H*W, 3) optical frame, z = 1, float32
        dz = rays @ R[2]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.float32(-o[2]) / dz  # the z-depth, since each ray's optical z is 1
        hx = o[0] + (rays @ R[0]) * t
        hy = o[1] + (rays @ R[1]) * t
        (x0, y0), (x1, y1) = self._floor_extent
        ok = (seg.reshape(-1) < 0) & (dz < -1e-6) & (t > sensors.RENDER_NEAR) & (t < sensors.RENDER_FAR) & \
            (hx >= x0) & (hx <= x1) & (hy >= y0) & (hy <= y1)
        rgb.reshape(-1, 3)[ok] = self._floor_rgb
        depth.reshape(-1)[ok] = t[ok]
        seg.reshape(-1)[ok] = self._floor

    def laser_scan(self) -> LaserScan:
        stamp = self.now()
        if self._scan_cache is not None and self._scan_cache.stamp == stamp:
            return self._scan_cache
        T = self.link_pose("base_range_sensor_link")
        rmax = hsrb.LASER_RANGE_MAX
        dirs_local = np.stack([np.cos(self._laser_angles), np.sin(self._laser_angles), np.zeros_like(self._laser_angles)])
        dirs = (T[:3, :3] @ dirs_local).T
        starts = T[:3, 3] + dirs * self._laser_start[:, None]
        ends = T[:3, 3] + dirs * rmax
        hits = p.rayTestBatch(starts.tolist(), ends.tolist(), numThreads=1, physicsClientId=self._client)
        frac = np.array([hit[2] if hit[0] >= 0 else np.nan for hit in hits])
        ranges = self._laser_start + frac * (rmax - self._laser_start)
        ranges[np.isnan(frac)] = np.inf
        inc = float(self._laser_angles[1] - self._laser_angles[0]) if len(self._laser_angles) > 1 else 0.0
        self._scan_cache = LaserScan(stamp, float(self._laser_angles[0]), inc, ranges, rmax, T)
        return self._scan_cache

    # ------------------------------------------------------------------ kinematics
    def link_pose(self, link: str) -> np.ndarray:
        if link not in self._link:
            raise KeyError(f"no link {link!r} in the robot model")
        idx = self._link[link]
        if idx < 0:
            pos, quat = p.getBasePositionAndOrientation(self.body, physicsClientId=self._client)
        else:
            st = p.getLinkState(self.body, idx, computeForwardKinematics=True, physicsClientId=self._client)
            pos, quat = st[4], st[5]
        return sensors.pose_matrix(pos, quat)

    def link_index(self, link: str) -> int:
        return self._link[link]

    def joint_index(self, joint: str) -> int:
        return self._joint[joint]

    @property
    def finger_links(self) -> tuple[tuple[int, int], tuple[int, int]]:
        return self._finger_links

    def urdf_path(self) -> str:
        return str(hsrb.urdf_path())

    def collision_checker(self, ignore_bodies: Sequence[int] = (), attached_body: int | None = None):
        """A checker of whole-body configurations against the scene, in a second PyBullet client.

        The scene is copied once (walls, tables, objects at their current poses, all static);
        checking never touches the running simulation. See :class:`capermoma_bt.sim.collision.SceneCollisionChecker`.
        """
        from capermoma_bt.sim.collision import SceneCollisionChecker  # import here: it opens a client

        if self._checker is None:
            if self._world_builder is None:
                raise RuntimeError("this SimRobot was built without a scene copier; use open_session()")
            self._checker = SceneCollisionChecker(self, self._world_builder)
        return self._checker.checker(ignore_bodies=ignore_bodies, attached_body=attached_body)

    def close(self) -> None:
        if self._checker is not None:
            self._checker.close()
            self._checker = None

    # ------------------------------------------------------------------ events
    def _event(self, kind: str, message: str) -> None:
        self.events.append(RobotEvent(self.now(), kind, message))
        if kind == "clipped" and message.startswith("base velocity"):
            # controllers ask for a hair over the limit all the time; the events list keeps them
            log.debug("%s", message)
        elif kind == "clipped":
            log.warning("%s", message)
        else:
            log.info("%s", message)
