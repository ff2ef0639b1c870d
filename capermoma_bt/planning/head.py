"""Head gaze: the pan and tilt that put a 3-D point on the head camera's optical axis.

The RGB-D sensor sits 0.215 m above, 0.080 m behind and 0.022 m left of the tilt axis, so
aiming the pan/tilt axes at the target (the closed form) misses it by up to tens of pixels at
close range. :func:`solve_head` starts from that closed form and refines it with Gauss-Newton
on the model's kinematics (pinocchio), minimising the target's normalised image coordinates
``(x/z, y/z)`` in the optical frame (z forward, x right, y down). The optical axis projects
to the principal point ``(cx, cy)`` of the intrinsics, so a solved target lands there.
"""

from __future__ import annotations

import math

import numpy as np

from capermoma_bt.geometry import wrap_angle
from capermoma_bt.lazy_modules import lazy_module
from capermoma_bt.planning.kinematics import HsrKinematics
from capermoma_bt.robot import hsrb_model
from capermoma_bt.robot.interface import CameraIntrinsics, Pose2D

pin = lazy_module("pinocchio")

CAMERA_FRAME = "head_rgbd_sensor_link"
PAN_JOINT, TILT_JOINT = hsrb_model.HEAD_JOINTS
PAN_LIMITS = hsrb_model.joint_limits(PAN_JOINT)
TILT_LIMITS = hsrb_model.joint_limits(TILT_JOINT)

#: The head camera's intrinsics at full resolution (hsrb_model constants).
DEFAULT_INTRINSICS = CameraIntrinsics(
    hsrb_model.CAMERA_WIDTH,
    hsrb_model.CAMERA_HEIGHT,
    hsrb_model.CAMERA_FX,
    hsrb_model.CAMERA_FY,
    hsrb_model.CAMERA_CX,
    hsrb_model.CAMERA_CY,
    hsrb_model.CAMERA_NEAR,
    hsrb_model.CAMERA_FAR,
)


def _head_q(kin: HsrKinematics, base: Pose2D, arm_lift: float, pan: float, tilt: float) -> np.ndarray:
    return kin.q_from_dict(
        {
            "odom_x_joint": base.x,
            "odom_y_joint": base.y,
            "odom_t_joint": base.theta,
            "arm_lift_joint": arm_lift,
            PAN_JOINT: pan,
            TILT_JOINT: tilt,
        }
    )


def _wrap_pan(angle: float, reference: float) -> float:
    """The representative of ``angle`` (mod 2 pi) within the pan limits closest to ``reference``.

    Outside the limits' reach (the blind sector behind the left shoulder) the nearer limit.
    """
    lo, hi = PAN_LIMITS
    candidates = [angle + 2.0 * math.pi * k for k in range(-2, 3)]
    inside = [c for c in candidates if lo <= c <= hi]
    if inside:
        return min(inside, key=lambda c: abs(c - reference))

    # the angular distance to each limit, both ways round
    def gap(limit: float) -> float:
        return abs(wrap_angle(angle - limit))

    return lo if gap(lo) < gap(hi) else hi


def _closed_form(target_base: np.ndarray, arm_lift: float) -> tuple[float, float]:
    """Pan/tilt aiming the pan and tilt axes (not the offset camera) at the target."""
    pan = math.atan2(target_base[1], target_base[0])
    head_z = 0.752 + hsrb_model.TORSO_RATIO * arm_lift + 0.215  # torso origin + camera height
    tilt = math.atan2(target_base[2] - head_z, math.hypot(target_base[0], target_base[1]))
    return pan, tilt


def camera_pose(kin: HsrKinematics, base_pose2d: Pose2D, arm_lift: float, pan: float, tilt: float) -> np.ndarray:
    """``T_map_camera`` (optical frame) for a base pose and head/arm-lift joints."""
    return kin.fk(_head_q(kin, base_pose2d, arm_lift, pan, tilt), CAMERA_FRAME)


def solve_head(
    target_xyz_map: np.ndarray | tuple[float, float, float],
    base_pose2d: Pose2D,
    arm_lift: float,
    current: tuple[float, float] | None = None,
    *,
    kin: HsrKinematics | None = None,
    max_iters: int = 20,
    tol: float = 1e-5,
) -> tuple[float, float]:
    """Pan and tilt that point the head camera's optical axis at a map point.

    Args:
        target_xyz_map: the point, map frame.
        base_pose2d: the base pose the head should look from.
        arm_lift: the arm lift joint (the torso, and with it the head, rises by half of it).
        current: the present (pan, tilt); picks the pan branch nearest to it (pan spans more
            than a turn's worth of angles on one side). None: the branch nearest zero.
        kin: the kinematics to use; pass one in loops, building it costs a few ms.
        max_iters: Gauss-Newton iterations at most.
        tol: stop when the normalised image error (radians, roughly) is below this.

    Returns:
        (pan, tilt) within the joint limits. A target outside the head's reach (the blind
        sector, too high or too low) gets the limit-clamped best effort: check
        :func:`pixel_error` when it matters.
    """
    kin = kin or HsrKinematics()
    target = np.asarray(target_xyz_map, dtype=float).reshape(3)
    T_map_base = base_pose2d.matrix()
    target_base = T_map_base[:3, :3].T @ (target - T_map_base[:3, 3])
    pan0, tilt0 = _closed_form(target_base, arm_lift)
    reference = current[0] if current is not None else 0.0
    pan = _wrap_pan(pan0, reference)
    tilt = float(np.clip(tilt0, *TILT_LIMITS))
    q = _head_q(kin, base_pose2d, arm_lift, pan, tilt)
    cols = kin.indices((PAN_JOINT, TILT_JOINT))
    ip, it = int(cols[0]), int(cols[1])
    for _ in range(max_iters):
        pose, jac = kin.frame_pose_and_jacobian(q, CAMERA_FRAME, cols, pin.LOCAL)
        p_c = pose[:3, :3].T @ (target - pose[:3, 3])
        x, y, z = p_c
        if z <= 1e-6:
            # behind the camera: the closed form was far off (target very close); turn toward it
            z = 1e-6
        err = np.array([x / z, y / z])
        if float(np.max(np.abs(err))) < tol:
            break
        # a fixed point seen from a moving frame: dp_c = -v - w x p_c
        v, w = jac[:3], jac[3:]
        dp = -v - np.cross(w.T, p_c).T
        de_dp = np.array([[1.0 / z, 0.0, -x / z**2], [0.0, 1.0 / z, -y / z**2]])
        J = de_dp @ dp
        step = np.linalg.lstsq(J, -err, rcond=None)[0]
        step = np.clip(step, -0.5, 0.5)  # keep far-off first steps in the linear regime
        q[ip] = float(np.clip(q[ip] + step[0], *PAN_LIMITS))
        q[it] = float(np.clip(q[it] + step[1], *TILT_LIMITS))
    return float(q[ip]), float(q[it])


def pixel_error(
    target_xyz_map: np.ndarray | tuple[float, float, float],
    base_pose2d: Pose2D,
    arm_lift: float,
    pan: float,
    tilt: float,
    *,
    kin: HsrKinematics | None = None,
    intrinsics: CameraIntrinsics = DEFAULT_INTRINSICS,
) -> tuple[float, float]:
    """(du, dv) pixels from the principal point to where the target projects (inf if behind)."""
    kin = kin or HsrKinematics()
    pose = camera_pose(kin, base_pose2d, arm_lift, pan, tilt)
    p_c = pose[:3, :3].T @ (np.asarray(target_xyz_map, dtype=float) - pose[:3, 3])
    if p_c[2] <= 1e-9:
        return math.inf, math.inf
    return float(intrinsics.fx * p_c[0] / p_c[2]), float(intrinsics.fy * p_c[1] / p_c[2])


def project(
    target_xyz_map: np.ndarray, T_map_camera: np.ndarray, intrinsics: CameraIntrinsics = DEFAULT_INTRINSICS
) -> tuple[float, float, float]:
    """(u, v, depth) of a map point in an image taken from ``T_map_camera`` (optical frame)."""
    p_c = T_map_camera[:3, :3].T @ (np.asarray(target_xyz_map, dtype=float) - T_map_camera[:3, 3])
    z = float(p_c[2])
    if z <= 1e-9:
        return math.nan, math.nan, z
    return intrinsics.fx * p_c[0] / z + intrinsics.cx, intrinsics.fy * p_c[1] / z + intrinsics.cy, z


def head_tracking_step(
    current: tuple[float, float], desired: tuple[float, float], dt: float, vel_limit: float = 1.0
) -> tuple[float, float]:
    """The next (pan, tilt) after ``dt`` seconds moving toward ``desired`` at most ``vel_limit``.

    Each joint moves independently at up to ``vel_limit`` rad/s (1.0 for both head joints in
    hsrb_model); the result stays within the joint limits.
    """
    max_step = max(vel_limit, 0.0) * max(dt, 0.0)
    out = []
    for value, goal, (lo, hi) in zip(current, desired, (PAN_LIMITS, TILT_LIMITS), strict=False):
        goal = float(np.clip(goal, lo, hi))
        out.append(float(np.clip(value + np.clip(goal - value, -max_step, max_step), lo, hi)))
    return out[0], out[1]
