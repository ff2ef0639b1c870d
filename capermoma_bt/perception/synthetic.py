"""Analytic synthetic scenes for tests and benchmarks: exact depth, labels and laser scans.

A :class:`SyntheticScene` holds solid spheres, solid axis-aligned boxes and an optional room (the
inside of an axis-aligned box: floor, walls, ceiling). :func:`render_frame` ray-casts it into a
:class:`~capermoma_bt.robot.interface.CameraFrame` (depth exact to float precision, instance
segmentation, Lambert-shaded colours); :func:`render_scan` casts a planar laser scan. No simulator
is involved, so perception and mapping can be tested against known geometry.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from capermoma_bt.robot.interface import CameraFrame, CameraIntrinsics, LaserScan

ROOM_ID = 0


@dataclass(frozen=True)
class Sphere:
    center: tuple[float, float, float]
    radius: float
    color: tuple[float, float, float]
    ident: int
    label: str = ""


@dataclass(frozen=True)
class Box:
    lo: tuple[float, float, float]
    hi: tuple[float, float, float]
    color: tuple[float, float, float]
    ident: int
    label: str = ""


@dataclass
class SyntheticScene:
    spheres: list[Sphere] = field(default_factory=list)
    boxes: list[Box] = field(default_factory=list)
    room: tuple[tuple[float, float, float], tuple[float, float, float]] | None = None
    room_color: tuple[float, float, float] = (0.6, 0.6, 0.6)

    def labels(self) -> dict[int, str]:
        parts: list[Sphere | Box] = [*self.spheres, *self.boxes]
        return {p.ident: p.label for p in parts if p.label}


def look_at(eye, target, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """``T_map_camera`` of an optical frame (z forward, x right, y down) at ``eye`` facing ``target``."""
    eye, target, up = (np.asarray(a, float) for a in (eye, target, up))
    z = target - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, up)
    if np.linalg.norm(x) < 1e-9:
        x = np.cross(z, np.array([1.0, 0.0, 0.0]))
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = x, y, z, eye
    return T


def default_intrinsics(width: int = 320, height: int = 240) -> CameraIntrinsics:
    """The HSR head camera's intrinsics (fx 537.5, fy 536.6 at 640 x 480), scaled."""
    return CameraIntrinsics(640, 480, 537.5, 536.6, 320.0, 244.6).scaled(width, height)


def raycast(
    scene: SyntheticScene, origins: np.ndarray, dirs: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Nearest hit along unit rays: distance ``t`` (inf: none), id, normal ``(N, 3)``, colour."""
    n = dirs.shape[0]
    best_t = np.full(n, np.inf)
    best_id = np.full(n, -1, np.int32)
    normal = np.zeros((n, 3))
    color = np.zeros((n, 3))
    o = np.broadcast_to(origins, dirs.shape)
    for s in scene.spheres:
        c = np.asarray(s.center)
        oc = o - c
        b = np.einsum("ij,ij->i", oc, dirs)
        disc = b * b - (np.einsum("ij,ij->i", oc, oc) - s.radius**2)
        ok = disc >= 0
        t = np.where(ok, -b - np.sqrt(np.where(ok, disc, 0.0)), np.inf)
        t = np.where(t > 1e-6, t, np.inf)
        better = t < best_t
        best_t[better], best_id[better] = t[better], s.ident
        p = o[better] + dirs[better] * t[better, None]
        normal[better] = (p - c) / s.radius
        color[better] = s.color
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / dirs
    for bx in scene.boxes:
        lo, hi = np.asarray(bx.lo), np.asarray(bx.hi)
        with np.errstate(invalid="ignore"):
            t0, t1 = (lo - o) * inv, (hi - o) * inv
        tmin = np.nanmax(np.minimum(t0, t1), axis=1)
        tmax = np.nanmin(np.maximum(t0, t1), axis=1)
        t = np.where((tmax >= tmin) & (tmin > 1e-6), tmin, np.inf)
        better = t < best_t
        best_t[better], best_id[better] = t[better], bx.ident
        axis = np.argmax(np.where(np.isfinite(np.minimum(t0, t1)), np.minimum(t0, t1), -np.inf)[better], axis=1)
        nrm = np.zeros((int(better.sum()), 3))
        nrm[np.arange(len(axis)), axis] = -np.sign(dirs[better][np.arange(len(axis)), axis])
        normal[better] = nrm
        color[better] = bx.color
    if scene.room is not None:
        lo, hi = np.asarray(scene.room[0]), np.asarray(scene.room[1])
        with np.errstate(invalid="ignore"):
            t_exit = np.where(dirs > 0, (hi - o) * inv, np.where(dirs < 0, (lo - o) * inv, np.inf))
        axis = np.argmin(t_exit, axis=1)
        t = t_exit[np.arange(n), axis]
        better = t < best_t
        best_t[better], best_id[better] = t[better], ROOM_ID
        nrm = np.zeros((n, 3))
        nrm[np.arange(n), axis] = -np.sign(dirs[np.arange(n), axis])
        normal[better] = nrm[better]
        color[better] = scene.room_color
    return best_t, best_id, normal, color


def render_frame(
    scene: SyntheticScene,
    T_map_camera: np.ndarray,
    intrinsics: CameraIntrinsics | None = None,
    stamp: float = 0.0,
    light=(0.3, 0.2, 1.0),
) -> CameraFrame:
    """Ray-cast an RGB-D frame. Depth is the optical-axis ``z`` (NaN where nothing is hit or
    beyond ``far``); segmentation is -1 where nothing labelled is hit."""
    intr = intrinsics or default_intrinsics()
    vv, uu = np.mgrid[0 : intr.height, 0 : intr.width].astype(float)
    rays_cam = np.stack([(uu - intr.cx) / intr.fx, (vv - intr.cy) / intr.fy, np.ones_like(uu)], axis=-1).reshape(-1, 3)
    norm = np.linalg.norm(rays_cam, axis=1)
    dirs = (rays_cam / norm[:, None]) @ T_map_camera[:3, :3].T
    t, ident, normal, color = raycast(scene, T_map_camera[:3, 3], dirs)
    depth = (t / norm).reshape(intr.height, intr.width).astype(np.float32)
    depth[~np.isfinite(depth) | (depth > intr.far)] = np.nan
    light_dir = np.asarray(light, float) / np.linalg.norm(light)
    shade = 0.35 + 0.65 * np.clip(np.abs(normal @ light_dir), 0.0, 1.0)
    rgb = (np.clip(color * shade[:, None], 0, 1) * 255).astype(np.uint8).reshape(intr.height, intr.width, 3)
    seg = ident.reshape(intr.height, intr.width).astype(np.int32)
    labels = scene.labels()
    seg[~np.isin(seg, list(labels))] = -1
    return CameraFrame(stamp, rgb, depth, seg, intr, T_map_camera, labels)


def render_scan(
    scene: SyntheticScene,
    T_map_laser: np.ndarray,
    n_beams: int = 720,
    fov: float = np.radians(270.0),
    range_max: float = 20.0,
    stamp: float = 0.0,
) -> LaserScan:
    """A planar laser scan (beams in the laser frame's x-y plane)."""
    angle_min = -fov / 2.0
    inc = fov / (n_beams - 1)
    a = angle_min + inc * np.arange(n_beams)
    dirs = np.stack([np.cos(a), np.sin(a), np.zeros_like(a)], axis=1) @ T_map_laser[:3, :3].T
    t, _, _, _ = raycast(scene, T_map_laser[:3, 3], dirs)
    ranges = np.where(t < range_max, t, np.inf)
    return LaserScan(stamp, angle_min, inc, ranges, range_max, T_map_laser)
