"""The simulated HSR-B: :class:`SimRobot` implements :class:`capermoma_bt.robot.interface.Robot`.

Everything a command asks for is carried out over sim time by controllers that run once per
physics step (:meth:`SimRobot.control_step`, called by :class:`capermoma_bt.sim.session.SimSession`
before each ``stepSimulation``):

* base: a velocity command in the base frame (or a goal, :meth:`SimRobot.move_base_to`) is
  clipped to 0.3 m/s and 1.5 rad/s, ramped by 3.0 m/s^2 and 15 rad/s^2, integrated, and tracked
  by position motors on the virtual joints ``odom_x/y/t_joint`` (:mod:`capermoma_bt.sim.base_control`).
  A contact of ``base_link`` with a static body (wall, table) removes the velocity component into
  it and is reported; the base never pushes furniture (which is static) and never passes through it;
* head, arm: synchronised straight lines in joint space at the velocity limits (times a
  speed scale), tracked by position motors; torso = 0.5 x arm_lift;
* gripper: both fingers driven in code (PyBullet ignores mimic tags) toward the commanded
  opening at 1 rad/s, coupled by a gear constraint so that they stay symmetric (one motor drives
  both on the real hand); closing squeezes with a limited force.

The head camera and the base laser render in :mod:`capermoma_bt.sim.rendering`, one frame and one
scan per sim time when they are read (:mod:`capermoma_bt.sim.streams`). Under ``--sensing odometry``
the robot does not know its true base pose: :mod:`capermoma_bt.sim.localisation` estimates it from
drifting wheel odometry and laser scan matching, and every pose this class reports (base, base
joints, links, camera, laser) is the estimate's; the truth is for the simulator itself and the
metrics (``ground_truth_*``).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pybullet as p

from capermoma_bt.geometry import wrap_angle
from capermoma_bt.planning.postures import STOW_POSE
from capermoma_bt.robot import hsrb_model as hm
from capermoma_bt.robot.interface import (
    HELD_OBJECT,
    AttachedCloud,
    CameraFrame,
    CameraIntrinsics,
    GripperState,
    LaserScan,
    Pose2D,
    WristWrench,
)
from capermoma_bt.robot.sensing import Sensing
from capermoma_bt.sim import hsrb, sensors
from capermoma_bt.sim.base_control import BaseController
from capermoma_bt.sim.hsr_body import HsrBody
from capermoma_bt.sim.joint_control import COMMANDABLE, ArmHeadController
from capermoma_bt.sim.localisation import BaseLocalisation
from capermoma_bt.sim.perceived_scene import RobotCheckers
from capermoma_bt.sim.rendering import BaseLaser, HeadCamera
from capermoma_bt.sim.streams import robot_streams
from capermoma_bt.sim.wrist_sensor import SENSOR_FRAME, SENSOR_JOINT, WristSensor

log = logging.getLogger(__name__)

#: The robot's neutral pose at start: the arm stowed (the HSR's "go" pose), the head straight ahead.
NEUTRAL_JOINTS: dict[str, float] = {
    **STOW_POSE,
    "head_pan_joint": 0.0,
    "head_tilt_joint": 0.0,
}

#: How often the laser scans for the localisation at least (s of sim time) when no one asks for a scan.
_LOCALISATION_SCAN_PERIOD = 0.1

_OPEN_TORQUE = 1.5  # Nm per finger when opening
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

    def __init__(
        self,
        client: int,
        clock: Callable[[], float],
        start: Pose2D,
        *,
        static_bodies: Sequence[int],
        floor: int,
        labels: Mapping[int, str],
        camera_size: tuple[int, int] = (320, 240),
        depth_noise: bool = True,
        rng: np.random.Generator | None = None,
        physics_dt: float = 1.0 / 240.0,
        start_joints: Mapping[str, float] | None = None,
        laser_rays: int = 541,
        world_builder: Callable[[int], Mapping[int, int]] | None = None,
        sensing: Sensing | None = None,
    ) -> None:
        self._client = client
        self._clock = clock
        self._dt = physics_dt
        self._static = set(static_bodies)
        self._floor = floor
        self._labels = dict(labels)
        self._rng = rng if rng is not None else np.random.default_rng(0)
        #: the realism steps that are on (capermoma_bt.robot.sensing); read-only for everyone else
        self.sensing = sensing if sensing is not None else Sensing()
        self.events: list[RobotEvent] = []

        self._model = HsrBody(client)
        self.body = self._model.body
        self._labels[self.body] = "robot"
        self._joint, self._link, self._limits = self._model.joint, self._model.link, self._model.limits
        self._base_link, self._finger_links = self._model.link["base_link"], self._model.finger_links

        # ---- state of the controllers
        self._base = BaseController(start)
        self._contact_bodies: set[int] = set()
        self._contact_flag = False
        self.base_contact_events: list[tuple[float, int]] = []

        q0 = dict(NEUTRAL_JOINTS)
        q0.update(start_joints or {})
        self._arm = ArmHeadController(q0, self._event, accel=self.sensing.arm_accel)
        self._setpoint = self._arm.setpoint  # the same dict: the motors track it

        self._grip_target = hsrb.hand_motor_for_width(0.0)
        self._grip_setpoint = 0.0
        self._grip_torque = _OPEN_TORQUE

        for name, value in (("odom_x_joint", start.x), ("odom_y_joint", start.y), ("odom_t_joint", start.theta)):
            p.resetJointState(self.body, self._joint[name], value, physicsClientId=client)
        for name, value in self._setpoint.items():
            p.resetJointState(self.body, self._joint[name], value, physicsClientId=client)
        p.resetJointState(
            self.body,
            self._joint["torso_lift_joint"],
            hm.TORSO_RATIO * self._setpoint["arm_lift_joint"],
            physicsClientId=client,
        )
        self._apply_motors()

        # ---- sensors
        self._camera = HeadCamera(
            client,
            floor=floor,
            static_bodies=static_bodies,
            labels=self._labels,
            camera_size=camera_size,
            depth_noise=depth_noise,
            rng=self._rng,
        )
        self._laser = BaseLaser(client, laser_rays)
        self._checks = RobotCheckers(self, world_builder)  # the true scene's copy, or the perceived scene
        # ---- localisation (--sensing odometry); its own generator, so the sensor noise stays as it was
        self._loc: BaseLocalisation | None = None
        if self.sensing.odometry:
            self._loc = BaseLocalisation(start, self._true_base, self._rng.spawn(1)[0])
        self.streams = robot_streams(
            self._camera,
            self._laser,
            self.ground_truth_link_pose,
            self._loc,
            on_frame=self._perceive_frame if self.sensing.perceived_scene else None,
            on_scan=self._perceive_scan if self.sensing.perceived_scene else None,
        )
        self._wrist: WristSensor | None = None
        if self.sensing.grasp_sensing:  # the wrist F/T sensor (docs/robot.md, "Sensing")
            hand = ("hand_palm_link", "hand_motor_dummy_link", *hsrb.FINGER_LINKS, *hsrb.FINGER_TIP_FRAMES)
            self._wrist = WristSensor(
                client,
                self.body,
                self._joint[SENSOR_JOINT],
                [self._link[n] for n in hand],
                np.random.default_rng(int(self._rng.integers(1 << 62))),
                physics_dt,
            )

    # ------------------------------------------------------------------ time
    @property
    def client(self) -> int:
        return self._client

    def now(self) -> float:
        return self._clock()

    # ------------------------------------------------------------------ base
    def base_pose(self) -> Pose2D:
        """The base pose the robot knows: the true one, or under ``odometry`` its estimate."""
        if self._loc is not None:
            return self._loc.pose()
        return self.ground_truth_base_pose()

    def ground_truth_base_pose(self) -> Pose2D:
        """The true base pose, from the virtual joints: for the simulator and the metrics, never for skills."""
        x, y, t = self._true_base()
        return Pose2D(float(x), float(y), wrap_angle(float(t)))

    def _true_base(self) -> np.ndarray:
        states = p.getJointStates(self.body, [self._joint[n] for n in hm.BASE_JOINTS], physicsClientId=self._client)
        return np.array([float(s[0]) for s in states])

    def localisation_error(self) -> tuple[float, float] | None:
        """Under ``odometry``: the estimate's position (m) and heading (rad) error; else None. For metrics."""
        return self._loc.error() if self._loc is not None else None

    def base_velocity(self) -> tuple[float, float, float]:
        """The current (ramped) velocity command in the base frame."""
        return tuple(float(v) for v in self._base.vel)  # type: ignore[return-value]

    def set_base_velocity(self, vx: float, vy: float, wz: float) -> None:
        cmd = np.array([vx, vy, wz], float)
        clipped = self._base.command(cmd)
        if not np.allclose(cmd, clipped):
            self._event(
                "clipped",
                f"base velocity ({vx:.3g}, {vy:.3g}, {wz:.3g}) clipped to "
                f"({clipped[0]:.3g}, {clipped[1]:.3g}, {clipped[2]:.3g}) (HSR limits)",
            )

    def stop_base(self) -> None:
        self._base.stop()

    def move_base_to(self, goal: Pose2D) -> None:
        """Drive straight to ``goal`` (map frame) within the limits; :meth:`base_moving` tells when done.

        A plain point-to-point move for scripts and tests (navigation skills plan paths and send
        velocities): translation and rotation at once, slowing down so as to stop at the goal.
        """
        self._base.goal = goal

    def base_moving(self) -> bool:
        return self._base.moving()

    def base_in_contact(self) -> bool:
        return self._contact_flag

    def clear_base_contact(self) -> None:
        self._contact_flag = False

    def _base_step(self, dt: float) -> None:
        # a goal (move_base_to) is driven to on the pose the robot knows
        vel = self._base.step(dt, frame=self._loc.estimate() if self._loc is not None else None)
        self._model.set_base_motors(self._base.pose, vel)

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
        if normals and not self._base.contact_normals:
            # stop pushing: hold where the base is now
            self._base.pose[:2] = [
                p.getJointState(self.body, self._joint[n], physicsClientId=self._client)[0] for n in hm.BASE_JOINTS[:2]
            ]
        self._base.contact_normals = normals
        self._contact_bodies = bodies

    # ------------------------------------------------------------------ joints
    def joint_positions(self) -> dict[str, float]:
        names = list(hm.BASE_JOINTS) + [
            "torso_lift_joint",
            *COMMANDABLE,
            "hand_l_proximal_joint",
            "hand_r_proximal_joint",
        ]
        states = p.getJointStates(self.body, [self._joint[n] for n in names], physicsClientId=self._client)
        out = {n: float(s[0]) for n, s in zip(names, states, strict=True)}
        out["hand_motor_joint"] = 0.5 * (out["hand_l_proximal_joint"] + out["hand_r_proximal_joint"])
        if self._loc is not None:  # the base joints the robot knows are its estimate
            out.update(zip(hm.BASE_JOINTS, (float(v) for v in self._loc.estimate()), strict=True))
        return out

    def joint_velocities(self) -> dict[str, float]:
        names = list(hm.BASE_JOINTS) + ["torso_lift_joint", *COMMANDABLE]
        states = p.getJointStates(self.body, [self._joint[n] for n in names], physicsClientId=self._client)
        return {n: float(s[1]) for n, s in zip(names, states, strict=True)}

    def command_joints(self, targets: Mapping[str, float], speed_scale: float = 1.0) -> dict[str, float]:
        clipped = self._arm.clip(targets)
        self._arm.command([clipped], speed_scale, self.joint_positions())
        return clipped

    def command_trajectory(self, waypoints: Sequence[Mapping[str, float]], speed_scale: float = 1.0) -> None:
        legs = [self._arm.clip(w) for w in waypoints]
        self._arm.command(legs, speed_scale, self.joint_positions())

    def joints_moving(self) -> bool:
        return self._arm.moving(self.joint_positions())

    # ------------------------------------------------------------------ gripper
    def open_gripper(self, width: float = hm.GRIPPER_MAX_OPENING) -> None:
        w = min(max(float(width), 0.0), hm.GRIPPER_MAX_OPENING)
        if w != float(width):
            self._event(
                "clipped", f"gripper width {width:.4g} outside [0, {hm.GRIPPER_MAX_OPENING}]; clipped to {w:.4g}"
            )
        self._grip_target = hsrb.hand_motor_for_width(w)
        self._grip_torque = _OPEN_TORQUE
        self._checks.released()  # an open hand holds nothing

    def close_gripper(self, force: float = 10.0) -> None:
        f = min(max(float(force), 0.0), 40.0)
        if f != float(force):
            self._event("clipped", f"gripper force {force:.4g} N outside [0, 40]; clipped to {f:.4g}")
        self._grip_target = _CLOSED_TARGET
        # the motor's torque limit sets the squeeze: force at the pads = torque / proximal length
        self._grip_torque = f * hsrb.FINGER_PROXIMAL_LENGTH

    def gripper_state(self) -> GripperState:
        ql, qr = (
            p.getJointState(self.body, self._joint[n], physicsClientId=self._client)
            for n in ("hand_l_proximal_joint", "hand_r_proximal_joint")
        )
        width = max(0.0, hsrb.FINGER_PROXIMAL_LENGTH * (math.sin(ql[0]) + math.sin(qr[0])))
        moving = abs(self._grip_setpoint - self._grip_target) > 1e-3 or max(abs(ql[1]), abs(qr[1])) > 0.02
        effort = 0.5 * (abs(ql[3]) + abs(qr[3]))
        if self.sensing.grasp_sensing:  # the real hand senses no contact ids
            return GripperState(width, moving, (), False, effort=effort, effort_limit=self._grip_torque)
        touched = [self._finger_contacts(links) for links in self._finger_links]
        both = bool(touched[0] & touched[1])
        return GripperState(
            width=width,
            moving=moving,
            contact_bodies=tuple(sorted(touched[0] | touched[1])),
            both_fingers_in_contact=both,
            effort=effort,
            effort_limit=self._grip_torque,
        )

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
        self._arm.step(dt)
        self._gripper_step(dt)
        self._apply_motors()

    def after_physics_step(self) -> None:
        """Read what the physics step did (contacts, odometry, the wrist sensor); call after each ``stepSimulation``."""
        self._after_step()
        if self._loc is not None:
            self._loc.after_step()
            if self.now() - self._loc.last_scan_stamp >= _LOCALISATION_SCAN_PERIOD - 1e-9:
                self.laser_scan()  # the localisation takes every new scan
        if self._wrist is not None:
            self._wrist.update()

    def _apply_motors(self) -> None:
        self._model.apply_motors(self._setpoint, self._grip_setpoint, self._grip_torque)

    # ------------------------------------------------------------------ sensors
    def wrist_wrench(self) -> WristWrench:
        if self._wrist is None:
            raise RuntimeError("the wrist force/torque sensor is on only with --sensing grasp_sensing")
        return self._wrist.reading(self.now(), self.link_pose(SENSOR_FRAME))

    def reset_wrist_wrench(self) -> None:
        if self._wrist is None:
            raise RuntimeError("the wrist force/torque sensor is on only with --sensing grasp_sensing")
        self._wrist.reset()

    def camera_intrinsics(self) -> CameraIntrinsics:
        return self._camera.intrinsics

    def camera_frame(self) -> CameraFrame:
        """Rendered from the true camera pose; its ``T_map_camera`` is the pose the robot knows."""
        return self.streams.frame(self.now())

    def laser_scan(self) -> LaserScan:
        """Cast from the true laser pose; under ``odometry`` it first corrects the estimate (scan matching),
        and its ``T_map_laser`` is the pose the robot knows."""
        return self.streams.scan(self.now())

    def _perceive_frame(self, frame: CameraFrame) -> None:
        """The robot's own 3-D map grows with every frame it takes (``perceived_scene``)."""
        self._checks.perceived().on_frame(frame, self._checker_defaults())

    def _perceive_scan(self, scan: LaserScan) -> None:
        self._checks.perceived().on_scan(scan)

    def sensors_between_ticks(self, *, every_sensor: bool = False) -> None:
        """After a tick's step: render ahead the sensors read at the last tick (``every_sensor``: all)."""
        self.streams.between_ticks(self.now(), every_sensor=every_sensor)

    # ------------------------------------------------------------------ kinematics
    def link_pose(self, link: str) -> np.ndarray:
        """A link's pose in the map, from the base pose the robot knows and the joint encoders."""
        T = self.ground_truth_link_pose(link)
        return self._loc.to_estimate(T) if self._loc is not None else T

    def ground_truth_link_pose(self, link: str) -> np.ndarray:
        """A link's true pose in the map: for the simulator and the metrics, never for skills."""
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

    def collision_checker(
        self, ignore_bodies: Sequence[int] = (), attached_body: int | str | AttachedCloud | None = None
    ):
        """A checker of whole-body configurations, in a second PyBullet client; see :class:`RobotCheckers`.

        ``attached_body`` :data:`HELD_OBJECT` (without ``perceived_scene``) is what is between the
        fingers, found here in the simulator.
        """
        if attached_body == HELD_OBJECT and not self.sensing.perceived_scene:
            touched = [self._finger_contacts(links) for links in self._finger_links]
            attached_body = min(touched[0] & touched[1], default=None)
        return self._checks.checker(ignore_bodies, attached_body, self._checker_defaults)

    def _checker_defaults(self) -> dict[str, float]:
        return {k if k.endswith("_joint") else f"{k}_joint": v for k, v in self.joint_positions().items()}

    def close(self) -> None:
        self._checks.close()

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
