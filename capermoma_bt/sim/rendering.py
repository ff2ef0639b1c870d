"""The simulated HSR's head camera and base laser: rendering frames and casting rays in PyBullet.

:class:`HeadCamera` renders RGB, depth and segmentation with TinyRenderer (hiding what the camera
cannot see, drawing the floor by ray casting, adding the depth noise model); :class:`BaseLaser`
casts the laser's rays. Both are owned by :class:`capermoma_bt.sim.robot.SimRobot`, whose
:class:`~capermoma_bt.sim.streams.SensorStreams` render one frame and cast one scan per sim time when
they are read; the maths is in :mod:`capermoma_bt.sim.sensors`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pybullet as p

from capermoma_bt.robot import hsrb_model as hm
from capermoma_bt.robot.interface import CameraFrame, CameraIntrinsics, LaserScan
from capermoma_bt.sim import hsrb, sensors


class HeadCamera:
    """The head RGB-D camera of one robot in one PyBullet client.

    Args:
        client: the PyBullet client id.
        floor: the floor body (drawn by ray casting; -1: none).
        static_bodies: walls and tables (skipped when wholly out of view).
        labels: body id -> label, for the frames' instance labels (read at each frame).
        camera_size: (width, height).
        depth_noise: add the depth noise model.
        rng: the generator of the depth noise.
    """

    def __init__(
        self,
        client: int,
        *,
        floor: int,
        static_bodies: Sequence[int],
        labels: Mapping[int, str],
        camera_size: tuple[int, int],
        depth_noise: bool,
        rng: np.random.Generator,
    ) -> None:
        self._client = client
        self._floor = floor
        self._labels = labels
        self._depth_noise = depth_noise
        self._rng = rng
        self._intr = sensors.xtion_intrinsics(*camera_size)
        self._proj = sensors.projection_matrix(self._intr)
        v, u = np.mgrid[0 : self._intr.height, 0 : self._intr.width].astype(np.float64)
        self._pixel_rays = (
            np.stack(
                [(u - self._intr.cx) / self._intr.fx, (v - self._intr.cy) / self._intr.fy, np.ones_like(u)], axis=-1
            )
            .reshape(-1, 3)
            .astype(np.float32)
        )
        self._cullable: list[tuple[int, tuple[float, ...]]] = []
        corners = []  # the corners of each cullable static body's AABB (they never move), homogeneous
        for body in [floor, *static_bodies]:
            shapes = p.getVisualShapeData(body, physicsClientId=client)
            if len(shapes) == 1:  # one visual on the base: alpha can hide it
                self._cullable.append((body, tuple(shapes[0][7])))
                lo, hi = p.getAABB(body, physicsClientId=client)
                corners += [[x, y, z, 1.0] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
        self._corners = np.array(corners, dtype=np.float64).reshape(-1, 4).T  # (4, 8 x bodies)
        self._always_hidden = np.array([body == floor for body, _ in self._cullable], dtype=bool)
        self._floor_extent = None
        self._floor_rgb = np.array([150, 150, 146], dtype=np.uint8)
        if floor >= 0:
            lo, hi = p.getAABB(floor, physicsClientId=client)
            self._floor_extent = ((lo[0], lo[1]), (hi[0], hi[1]))
            rgba = p.getVisualShapeData(floor, physicsClientId=client)[0][7]
            # TinyRenderer's shade of an upward face under its default light: ~0.95 of the colour
            self._floor_rgb = (np.array(rgba[:3]) * 255.0 * 0.95).round().astype(np.uint8)

    @property
    def intrinsics(self) -> CameraIntrinsics:
        return self._intr

    def frame(self, stamp: float, T: np.ndarray) -> CameraFrame:
        """The frame seen from camera pose ``T`` (map frame, optical axes) at sim time ``stamp``."""
        w, h = self._intr.width, self._intr.height
        hidden = self._cull_for_camera(T)
        try:
            _, _, rgba, zbuf, seg = p.getCameraImage(
                w,
                h,
                sensors.view_matrix(T),
                self._proj,
                shadow=0,
                renderer=p.ER_TINY_RENDERER,
                physicsClientId=self._client,
            )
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
        return CameraFrame(stamp, rgb, depth, segmentation, self._intr, T, labels)

    def skip(self, stamp: float) -> None:
        """Draw the noise of the frame at ``stamp`` without rendering it (nobody reads it).

        The noise generator then stands where rendering the frame would have left it, so the next
        rendered frame gets the same noise as when every frame was rendered.
        """
        if self._depth_noise:
            sensors.depth_noise_draws((self._intr.height, self._intr.width), self._rng)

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
        # every body at once: (3, bodies, 8 corners) in the camera frame
        x, y, z = (T_cam_map @ self._corners)[:3].reshape(3, len(self._cullable), 8)
        az = np.abs(z)
        ahead = np.all(z > 0, axis=1)
        out_of_view = (
            np.all(z < sensors.RENDER_NEAR, axis=1)
            | (ahead & np.all(x > tx * az + 1e-9, axis=1))
            | (ahead & np.all(x < -tx * az, axis=1))
            | (ahead & np.all(y > ty * az, axis=1))
            | (ahead & np.all(y < -ty * az, axis=1))
        )
        hidden = []
        for (body, rgba), hide in zip(self._cullable, self._always_hidden | out_of_view, strict=True):
            if hide:
                p.changeVisualShape(body, -1, rgbaColor=[rgba[0], rgba[1], rgba[2], 0.0], physicsClientId=self._client)
                hidden.append((body, list(rgba)))
        return hidden

    def _floor_pixels(self, T_map_cam: np.ndarray, rgb: np.ndarray, depth: np.ndarray, seg: np.ndarray) -> None:
        """Ray-cast the floor plane (z = 0) into the pixels where nothing else was drawn."""
        if self._floor_extent is None:
            return
        R, o = T_map_cam[:3, :3].astype(np.float32), T_map_cam[:3, 3]
        rays = self._pixel_rays  # (H*W, 3) optical frame, z = 1, float32
        seg_flat = seg.reshape(-1)
        empty = np.flatnonzero(seg_flat < 0)  # only where nothing was drawn (elementwise maths: same values)
        dz = (rays @ R[2])[empty]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.float32(-o[2]) / dz  # the z-depth, since each ray's optical z is 1
        hx = o[0] + (rays @ R[0])[empty] * t
        hy = o[1] + (rays @ R[1])[empty] * t
        (x0, y0), (x1, y1) = self._floor_extent
        ok = (
            (dz < -1e-6)
            & (t > sensors.RENDER_NEAR)
            & (t < sensors.RENDER_FAR)
            & (hx >= x0)
            & (hx <= x1)
            & (hy >= y0)
            & (hy <= y1)
        )
        hit = empty[ok]
        rgb.reshape(-1, 3)[hit] = self._floor_rgb
        depth.reshape(-1)[hit] = t[ok]
        seg_flat[hit] = self._floor


class BaseLaser:
    """The base laser (270 degrees, ``rays`` rays) of one robot in one PyBullet client."""

    def __init__(self, client: int, rays: int) -> None:
        self._client = client
        self._laser_angles = np.linspace(-hsrb.LASER_FOV / 2.0, hsrb.LASER_FOV / 2.0, int(rays))
        self._laser_start = sensors.laser_ray_starts(self._laser_angles, hsrb.LASER_XYZ[0], hm.BASE_RADIUS + 0.003)

    def scan(self, stamp: float, T: np.ndarray) -> LaserScan:
        """The scan from laser pose ``T`` (map frame) at sim time ``stamp``."""
        rmax = hsrb.LASER_RANGE_MAX
        dirs_local = np.stack(
            [np.cos(self._laser_angles), np.sin(self._laser_angles), np.zeros_like(self._laser_angles)]
        )
        dirs = (T[:3, :3] @ dirs_local).T
        starts = T[:3, 3] + dirs * self._laser_start[:, None]
        ends = T[:3, 3] + dirs * rmax
        hits = p.rayTestBatch(starts.tolist(), ends.tolist(), numThreads=1, physicsClientId=self._client)
        frac = np.array([hit[2] if hit[0] >= 0 else np.nan for hit in hits])
        ranges = self._laser_start + frac * (rmax - self._laser_start)
        ranges[np.isnan(frac)] = np.inf
        inc = float(self._laser_angles[1] - self._laser_angles[0]) if len(self._laser_angles) > 1 else 0.0
        return LaserScan(stamp, float(self._laser_angles[0]), inc, ranges, rmax, T)
