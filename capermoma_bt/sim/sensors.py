"""Camera and laser maths for the simulated HSR: projection from intrinsics, depth, noise, rays.

Plain numpy; the PyBullet calls stay in :mod:`capermoma_bt.sim.robot`.
"""

from __future__ import annotations

import numpy as np

from capermoma_bt.geometry import wrap_angle  # noqa: F401 - sensors.wrap_angle, for its users
from capermoma_bt.robot.camera_model import xtion_intrinsics  # noqa: F401 - sensors.xtion_intrinsics, for its users
from capermoma_bt.robot.interface import CameraIntrinsics

#: Render planes: nearer/farther than the sensor's valid range, so that close objects still
#: occlude and far walls still show in RGB; depth outside [near, far] of the intrinsics is NaN.
RENDER_NEAR = 0.05
RENDER_FAR = 30.0

#: GL camera (x right, y up, looking down -z) from the optical frame (x right, y down, z forward).
_OPTICAL_TO_GL = np.diag([1.0, -1.0, -1.0, 1.0])


def projection_matrix(intr: CameraIntrinsics, near: float = RENDER_NEAR, far: float = RENDER_FAR) -> list[float]:
    """OpenGL projection (column-major, 16 floats) reproducing a pinhole camera.

    Pixel centres follow OpenCV: pixel ``u`` covers [u - 0.5, u + 0.5], so the image spans
    [-0.5, W - 0.5]. The image's row 0 is its top.
    """
    w, h = intr.width, intr.height
    m = np.array(
        [
            [2.0 * intr.fx / w, 0.0, 1.0 - 2.0 * (intr.cx + 0.5) / w, 0.0],
            [0.0, 2.0 * intr.fy / h, 2.0 * (intr.cy + 0.5) / h - 1.0, 0.0],
            [0.0, 0.0, -(far + near) / (far - near), -2.0 * far * near / (far - near)],
            [0.0, 0.0, -1.0, 0.0],
        ]
    )
    return m.T.reshape(-1).tolist()


def view_matrix(T_map_optical: np.ndarray) -> list[float]:
    """OpenGL view matrix (column-major) of a camera whose optical frame is ``T_map_optical``."""
    T_map_gl = T_map_optical @ _OPTICAL_TO_GL
    return np.linalg.inv(T_map_gl).T.reshape(-1).tolist()


def linearize_depth(buffer: np.ndarray, near: float = RENDER_NEAR, far: float = RENDER_FAR) -> np.ndarray:
    """Metric z-depth (along the optical axis) from an OpenGL depth buffer in [0, 1]."""
    d = np.asarray(buffer, dtype=np.float32)
    return np.float32(far * near) / (np.float32(far) - np.float32(far - near) * d)


def depth_sigma(z: np.ndarray) -> np.ndarray:
    """Axial noise (1 sigma, m) of a structured-light sensor at depth ``z``.

    The Kinect/Xtion model of Nguyen, Izadi and Lovell (3DIMPVT 2012):
    sigma = 0.0012 + 0.0019 (z - 0.4)^2.
    """
    return 0.0012 + 0.0019 * (z - 0.4) ** 2


def depth_noise_draws(
    shape: tuple[int, ...], rng: np.random.Generator, dropout: float = 0.01
) -> tuple[np.ndarray, np.ndarray | None]:
    """What one frame's depth noise draws from ``rng``: standard normals and (with drop-outs) uniforms.

    A frame that is not rendered draws them all the same (:meth:`capermoma_bt.sim.rendering.HeadCamera.skip`),
    so the frames after it get the same noise whether or not it was rendered.
    """
    normal = rng.standard_normal(shape, dtype=np.float32)
    uniform = rng.random(shape, dtype=np.float32) if dropout > 0.0 else None
    return normal, uniform


def apply_depth_noise(depth: np.ndarray, rng: np.random.Generator, dropout: float = 0.01) -> np.ndarray:
    """Gaussian axial noise growing with z^2, plus random drop-outs (NaN)."""
    z = depth.astype(np.float32)
    normal, uniform = depth_noise_draws(z.shape, rng, dropout)
    noisy = z + normal * depth_sigma(z)
    if uniform is not None:
        noisy[uniform < dropout] = np.nan
    return noisy


def mask_depth_range(depth: np.ndarray, intr: CameraIntrinsics) -> np.ndarray:
    """NaN where the depth is outside the sensor's valid range."""
    out = depth.copy()
    out[~((out >= intr.near) & (out <= intr.far))] = np.nan
    return out


def laser_ray_starts(angles: np.ndarray, laser_x: float, base_radius: float) -> np.ndarray:
    """Distance along each ray from the laser to the base's outline (a circle of ``base_radius``).

    The laser sits inside the base's collision cylinder; rays start where they leave it, so
    that they do not hit the robot's own base (the real scanner looks out of a window).
    """
    s = laser_x * np.sin(angles)
    return -laser_x * np.cos(angles) + np.sqrt(np.maximum(base_radius**2 - s * s, 0.0))


def pose_matrix(position, quaternion) -> np.ndarray:
    """4x4 from a PyBullet position and quaternion (x, y, z, w)."""
    x, y, z, w = quaternion
    m = np.eye(4)
    m[:3, :3] = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]
    m[:3, 3] = position
    return m
