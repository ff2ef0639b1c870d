"""The robot interface skills use to act and sense.

A :class:`Robot` is a Protocol, so that a real HSR could stand behind it one day; the
PyBullet implementation lives in :mod:`capermoma_bt.sim`. Every command is non-blocking:
it sets a goal that the robot carries out over simulated time, within the real robot's
limits; a skill checks progress on later ticks. Every reading carries its sim time.

Frames: ``map`` is the world frame (z up); poses are 4x4 homogeneous matrices (numpy) unless
a :class:`Pose2D` is named.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np


@dataclass(frozen=True)
class Pose2D:
    """A base pose on the floor: x, y in metres, theta in radians."""

    x: float
    y: float
    theta: float

    def as_array(self) -> np.ndarray:
        return np.array([self.x, self.y, self.theta], dtype=float)

    @classmethod
    def from_string(cls, text: str) -> Pose2D:
        """``"x;y;theta"`` (theta may be left out), BehaviorTree.CPP's convertFromString convention, so a
        tree file may write a pose port as a literal: ``<MoveBase goal="1.0;2.0;0.5"/>``."""
        parts = [p.strip() for p in text.split(";")]
        if len(parts) not in (2, 3) or not all(parts):
            raise ValueError(f"{text!r} is not a valid Pose2D (write x;y;theta, e.g. 1.0;2.0;0.5)")
        try:
            values = [float(p) for p in parts]
        except ValueError:
            raise ValueError(f"{text!r} is not a valid Pose2D (write x;y;theta, e.g. 1.0;2.0;0.5)") from None
        return cls(values[0], values[1], values[2] if len(values) == 3 else 0.0)

    def matrix(self, z: float = 0.0) -> np.ndarray:
        c, s = np.cos(self.theta), np.sin(self.theta)
        m = np.eye(4)
        m[:2, :2] = [[c, -s], [s, c]]
        m[:3, 3] = [self.x, self.y, z]
        return m


@dataclass(frozen=True)
class CameraIntrinsics:
    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    near: float = 0.2
    far: float = 5.0

    def matrix(self) -> np.ndarray:
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def scaled(self, width: int, height: int) -> CameraIntrinsics:
        sx, sy = width / self.width, height / self.height
        return CameraIntrinsics(
            width, height, self.fx * sx, self.fy * sy, self.cx * sx, self.cy * sy, self.near, self.far
        )


@dataclass(frozen=True)
class CameraFrame:
    """One RGB-D image of the head camera.

    ``depth`` is in metres (NaN where invalid: out of range or noise drop-out).
    ``segmentation`` holds instance ids (ground truth, -1 for none) and ``instance_labels`` maps
    ids to object labels: only the oracle detector and the metrics may use them.
    ``T_map_camera`` is the optical frame (z forward, x right, y down) in the map frame.
    """

    stamp: float
    rgb: np.ndarray  # (H, W, 3) uint8
    depth: np.ndarray  # (H, W) float32, metres
    segmentation: np.ndarray  # (H, W) int32 instance ids
    intrinsics: CameraIntrinsics
    T_map_camera: np.ndarray
    instance_labels: Mapping[int, str] = field(default_factory=dict)


@dataclass(frozen=True)
class LaserScan:
    """A planar scan of the base laser; angles in the laser frame, ranges in metres (inf: no hit)."""

    stamp: float
    angle_min: float
    angle_increment: float
    ranges: np.ndarray
    range_max: float
    T_map_laser: np.ndarray

    def angles(self) -> np.ndarray:
        return self.angle_min + self.angle_increment * np.arange(len(self.ranges))

    def points_map(self) -> np.ndarray:
        """Hit points (N, 2) in the map frame (no-hit rays dropped)."""
        a = self.angles()
        ok = np.isfinite(self.ranges) & (self.ranges < self.range_max)
        r = self.ranges[ok]
        pts = np.stack([r * np.cos(a[ok]), r * np.sin(a[ok]), np.zeros_like(r), np.ones_like(r)])
        return (self.T_map_laser @ pts)[:2].T


@dataclass(frozen=True)
class GripperState:
    """The hand as its motor reports it, plus (without ``--sensing grasp_sensing``) the simulator's contacts.

    ``contact_bodies`` and ``both_fingers_in_contact`` are the simulator's contact ids: the real HSR
    does not sense them, and with the ``grasp_sensing`` step they are always empty / ``False``; held,
    slipped and missed then come from ``width``, ``effort`` and the wrist sensor
    (:mod:`capermoma_bt.grasping.grasp_state`).
    """

    width: float  # fingertip separation, metres
    moving: bool
    contact_bodies: tuple[int, ...]  # body ids touched by either finger
    both_fingers_in_contact: bool
    effort: float = 0.0  # the hand motor's torque now, N m (magnitude)
    effort_limit: float = 0.0  # the torque limit the last open/close command set, N m


#: ``attached_body`` of :meth:`Robot.collision_checker` for "what the hand holds now" (no body id).
HELD_OBJECT = "held"


@dataclass(frozen=True)
class AttachedCloud:
    """``attached_body`` of :meth:`Robot.collision_checker`: what the hand holds, as the robot perceived it.

    With the ``perceived_scene`` realism step the checker carries these points with the palm: the
    robot's own reconstruction of the object (its TSDF cloud), in the ``hand_palm_link`` frame of the
    grasp it executed.
    """

    points: np.ndarray  # (N, 3), hand_palm_link frame


@dataclass(frozen=True)
class WristWrench:
    """A reading of the wrist's 6-axis force/torque sensor (between the arm and the hand).

    Gravity-compensated for the hand's own weight, low-pass filtered, minus the offset of the last
    :meth:`Robot.reset_wrist_wrench`. ``force`` (N) and ``torque`` (N m) are in the sensor's frame,
    ``T_map_sensor`` its pose; the wrist holds a lifted object up, so its weight reads as
    ``+m g`` along the map's z (:meth:`force_map`).
    """

    stamp: float
    force: np.ndarray  # (3,) N, sensor frame
    torque: np.ndarray  # (3,) N m, sensor frame
    T_map_sensor: np.ndarray

    def force_map(self) -> np.ndarray:
        """The force in the map frame (3,)."""
        return self.T_map_sensor[:3, :3] @ self.force


class CollisionChecker(Protocol):
    """Whether a whole-body configuration is free of collisions with the scene."""

    def __call__(self, q: Mapping[str, float]) -> bool: ...


@runtime_checkable
class Robot(Protocol):
    """What a skill may ask of the robot. All motion is carried out over sim time."""

    # ---- time -----------------------------------------------------------------------
    def now(self) -> float:
        """Sim time, seconds."""

    # ---- base -----------------------------------------------------------------------
    def base_pose(self) -> Pose2D: ...

    def set_base_velocity(self, vx: float, vy: float, wz: float) -> None:
        """Velocity in the base frame; clipped to the HSR's limits, ramped by its accelerations."""

    def stop_base(self) -> None: ...

    def base_in_contact(self) -> bool:
        """Whether the base touched anything since the last call to :meth:`clear_base_contact`."""

    def clear_base_contact(self) -> None: ...

    # ---- joints (arm, head, torso follows arm_lift) -------------------------------
    def joint_positions(self) -> dict[str, float]: ...

    def command_joints(self, targets: Mapping[str, float], speed_scale: float = 1.0) -> dict[str, float]:
        """Move the named joints toward ``targets`` at their velocity limits (times ``speed_scale``).

        Returns the targets after clipping to the joint limits.
        """

    def command_trajectory(self, waypoints: Sequence[Mapping[str, float]], speed_scale: float = 1.0) -> None:
        """Follow joint waypoints in order, each leg at the velocity limits."""

    def joints_moving(self) -> bool: ...

    # ---- gripper --------------------------------------------------------------------
    def open_gripper(self, width: float = 0.135) -> None: ...

    def close_gripper(self, force: float = 10.0) -> None: ...

    def gripper_state(self) -> GripperState: ...

    # ---- sensors ------------------------------------------------------------------
    def wrist_wrench(self) -> WristWrench:
        """The wrist force/torque sensor's reading (with ``--sensing grasp_sensing``)."""

    def reset_wrist_wrench(self) -> None:
        """Zero the wrist sensor at its current reading (do it with the hand empty, before a grasp)."""

    def camera_frame(self) -> CameraFrame:
        """The head camera's current image (rendered at most once per sim time)."""

    def camera_intrinsics(self) -> CameraIntrinsics: ...

    def laser_scan(self) -> LaserScan: ...

    # ---- kinematics ---------------------------------------------------------------
    def link_pose(self, link: str) -> np.ndarray:
        """4x4 pose of a link in the map frame."""

    def urdf_path(self) -> str:
        """The URDF of the model the simulator drives (the kinematics library loads it too)."""

    def collision_checker(
        self, ignore_bodies: Sequence[int] = (), attached_body: int | str | AttachedCloud | None = None
    ) -> CollisionChecker:
        """A checker of whole-body configurations (joint names incl. odom_x/y/t) against the scene.

        ``attached_body``: an object that moves with the hand; :data:`HELD_OBJECT` for whatever the
        hand holds now; an :class:`AttachedCloud` (the robot's own model of it, ``perceived_scene``).
        """


#: A callable a planner may use to check a configuration.
ValidityFn = Callable[[Mapping[str, float]], bool]
