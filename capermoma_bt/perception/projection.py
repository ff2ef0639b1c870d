"""Pixels to 3-D points and back (thesis section 4.2.4, eqs. 4.5-4.8).

With the intrinsic matrix K = [[fx, 0, cx], [0, fy, cy], [0, 0, 1]] a pixel (u, v) with depth z
is the point, in the camera's optical frame (z forward, x right, y down),

    x = (u - cx) z / fx        (4.6)
    y = (v - cy) z / fy        (4.7)
    z = z                      (4.8)

which ``frame.T_map_camera`` takes to the map frame. Pixel centres sit at integer coordinates.
"""

from __future__ import annotations

import numpy as np

from capermoma_bt.perception.detection import Detection
from capermoma_bt.robot.interface import CameraFrame, CameraIntrinsics


def backproject(u, v, z, intrinsics: CameraIntrinsics) -> np.ndarray:
    """Eqs. 4.6-4.8: pixel(s) and depth(s) to camera-frame point(s), shape ``(..., 3)``."""
    u, v, z = np.asarray(u, float), np.asarray(v, float), np.asarray(z, float)
    x = (u - intrinsics.cx) * z / intrinsics.fx
    y = (v - intrinsics.cy) * z / intrinsics.fy
    return np.stack(np.broadcast_arrays(x, y, z), axis=-1)


def transform_points(T: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Apply a 4x4 transform to points ``(..., 3)``."""
    pts = np.asarray(points, float)
    return pts @ T[:3, :3].T + T[:3, 3]


def depth_to_points(
    frame: CameraFrame, mask: np.ndarray | None = None, stride: int = 1, frame_id: str = "map"
) -> np.ndarray:
    """Valid (finite, positive) depth pixels as points ``(N, 3)``, in ``"map"`` or ``"camera"``.

    ``mask`` restricts the pixels; ``stride`` keeps every n-th row and column.
    """
    depth = frame.depth[::stride, ::stride]
    vv, uu = np.mgrid[0 : frame.depth.shape[0] : stride, 0 : frame.depth.shape[1] : stride]
    ok = np.isfinite(depth) & (depth > 0)
    if mask is not None:
        ok &= mask[::stride, ::stride]
    pts = backproject(uu[ok], vv[ok], depth[ok], frame.intrinsics)
    return transform_points(frame.T_map_camera, pts) if frame_id == "map" else pts


def mask_depths(det: Detection, frame: CameraFrame) -> np.ndarray:
    """The valid depths (finite, > 0, within the camera's near/far range) under a mask."""
    d = frame.depth[det.mask]
    intr = frame.intrinsics
    return d[np.isfinite(d) & (d > 0) & (d >= intr.near * 0.5) & (d <= intr.far * 1.5)]


def detection_point(det: Detection, frame: CameraFrame, min_valid_pixels: int = 3) -> np.ndarray | None:
    """The detection's 3-D point in the map frame, or ``None`` when its depth is unusable.

    The box centre gives the ray (as in the thesis); the depth is the median of the mask's valid
    depths rather than the single depth at the centre pixel, which can miss the object (a box's
    centre need not lie on the mask) or be NaN. Fewer than ``min_valid_pixels`` valid depths give
    ``None``.
    """
    depths = mask_depths(det, frame)
    if depths.size < min_valid_pixels:
        return None
    u, v = det.center()
    p_cam = backproject(u, v, float(np.median(depths)), frame.intrinsics)
    return transform_points(frame.T_map_camera, p_cam)


def mask_centroid_point(det: Detection, frame: CameraFrame, min_valid_pixels: int = 3) -> np.ndarray | None:
    """The median (per axis) of the mask's back-projected points in the map frame, or ``None``.

    A steadier estimate than :func:`detection_point` for partly occluded objects, whose box
    centre is off the object.
    """
    depth = frame.depth
    ok = det.mask & np.isfinite(depth) & (depth > 0)
    if np.count_nonzero(ok) < min_valid_pixels:
        return None
    vv, uu = np.nonzero(ok)
    pts = backproject(uu, vv, depth[vv, uu], frame.intrinsics)
    return transform_points(frame.T_map_camera, np.median(pts, axis=0))


def project(xyz_map, frame: CameraFrame) -> tuple[np.ndarray, np.ndarray, np.ndarray] | tuple[float, float, float]:
    """Map-frame point(s) to pixel coordinates and depth ``(u, v, z)``.

    For a single point ``(3,)`` returns floats; for ``(N, 3)`` arrays. Points behind the camera
    have ``z <= 0`` (their u, v are then meaningless).
    """
    pts = np.asarray(xyz_map, float)
    T_cam_map = np.linalg.inv(frame.T_map_camera)
    p = transform_points(T_cam_map, pts)
    z = p[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        u = frame.intrinsics.fx * p[..., 0] / z + frame.intrinsics.cx
        v = frame.intrinsics.fy * p[..., 1] / z + frame.intrinsics.cy
    if pts.ndim == 1:
        return float(u), float(v), float(z)
    return u, v, z


def in_image(u: float, v: float, frame: CameraFrame, margin_px: float = 0.0) -> bool:
    """Whether continuous pixel coordinates fall inside the image (minus a margin)."""
    h, w = frame.depth.shape
    return bool(margin_px - 0.5 <= u <= w - 0.5 - margin_px and margin_px - 0.5 <= v <= h - 0.5 - margin_px)
