"""Targeted volumetric mapping with open3d TSDF volumes (thesis section 4.2.6).

The thesis used Voxblox++ and integrated the depth pixels that the instance segmentation gave to
the target. :class:`TargetMapper` does the same with two open3d tensor ``VoxelBlockGrid`` s
(sparse blocks of 16^3 voxels holding tsdf, weight and colour; the legacy
``ScalableTSDFVolume`` of open3d 0.20 returned empty clouds on our synthetic data):

- the *target* volume (voxel 5 mm, truncation 2.5 cm) integrates only the target mask's pixels,
  after two clean-ups against pixels that are not the object: the mask is eroded by
  ``mask_erode_px`` (boundary pixels mix object and background depth; skipped when erosion
  would remove more than half a small mask) and depths farther than ``depth_band_m`` from the
  mask's median depth are dropped (background seen through a loose mask);
- the *scene* volume (voxel 2 cm, truncation 8 cm) integrates all valid depth up to
  ``scene_max_depth``, from the depth image subsampled by ``scene_downsample`` (its footprint at
  3 m is about a voxel), for collision checking around the target.

Depth: ``frame.depth`` is metres with NaN for invalid; NaN and masked-out pixels become 0, which
open3d skips. Extrinsic (world to camera) = inverse(``frame.T_map_camera``). Surface points are
the TSDF's zero crossings with weight ``>= weight_threshold`` (integrations that saw the voxel);
their normals are the TSDF's normalised gradient, which points out of the object.

Sufficiency (:meth:`TargetMapper.sufficient`): the thesis grasped once "enough" of the object was
seen. We require (a) at least ``min_points`` surface points in the target cloud, (b) at least
``min_views`` integrated views, and (c) a spread of viewing directions: the largest angle between
two views' directions (target centre to camera) of at least ``min_view_angle_spread_deg``, since
one viewpoint sees only one side. Optionally (d) a minimum ``normal_coverage``: the fraction of
26 directions on the sphere (Fibonacci lattice) that at least 3 surface normals point nearest to.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from capermoma_bt.lazy_modules import lazy_module
from capermoma_bt.robot.interface import CameraFrame

cv2 = lazy_module("cv2")
if TYPE_CHECKING:
    from open3d.t.geometry import VoxelBlockGrid

o3d = lazy_module("open3d")  # ~1 s to import: only when a map is built (see capermoma_bt.lazy_modules)
o3c = lazy_module("open3d.core")


def fibonacci_sphere(n: int) -> np.ndarray:
    """``n`` unit vectors spread evenly over the sphere."""
    i = np.arange(n) + 0.5
    z = 1.0 - 2.0 * i / n
    r = np.sqrt(1.0 - z * z)
    phi = i * math.pi * (3.0 - math.sqrt(5.0))
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)


_COVERAGE_DIRECTIONS = fibonacci_sphere(26)


@dataclass(frozen=True)
class IntegrationReport:
    """What one :meth:`TargetMapper.integrate` call added."""

    target_pixels: int
    scene_pixels: int


@dataclass(frozen=True)
class SurfaceStats:
    """How much of the target has been observed.

    Attributes:
        points: Surface points in the target cloud.
        views: Integrated views with target pixels.
        view_spread_deg: Largest angle between two views' directions (deg).
        normal_coverage: Fraction of 26 sphere directions with at least 3 normals nearest them.
        extent: ``(3,)`` axis-aligned size of the target cloud (m).
        center: ``(3,)`` centre of its bounding box (map frame), NaN when empty.
    """

    points: int
    views: int
    view_spread_deg: float
    normal_coverage: float
    extent: np.ndarray
    center: np.ndarray


@dataclass(frozen=True)
class MapperSettings:
    """The volumes' resolutions and the clean-ups of :class:`TargetMapper` (see the module doc).

    Attributes:
        target_voxel, target_trunc: Target volume voxel size and truncation distance (m).
        scene_voxel, scene_trunc: Scene volume voxel size and truncation distance (m).
        target_max_depth, scene_max_depth: Depth beyond this is not integrated (m).
        scene_downsample: Pixel subsampling of the scene's depth image (below 1: 1).
        mask_erode_px: Erosion of the target mask (pixels).
        depth_band_m: Keep mask depths within this of their median (m).
        min_mask_pixels: Fewer valid target pixels than this are not integrated.
        weight_threshold: Surface voxels need at least this weight (0.5: seen once).
        scene_block_count: Initial block capacity of the scene grid. open3d grows the hash map when
            more blocks are touched (same voxels, same clouds), and allocating and clearing the
            capacity up front costs ~0.2 ms per block (20000 blocks: 1.6 GB, 2-4 s per grid), so it
            starts small: a room's scene touches a few hundred 0.32 m blocks.
        target_block_count: Initial block capacity of the target grid (grows the same way; an
            object touches a few dozen 8 cm blocks).
    """

    target_voxel: float = 0.005
    target_trunc: float = 0.025
    scene_voxel: float = 0.02
    scene_trunc: float = 0.08
    target_max_depth: float = 3.0
    scene_max_depth: float = 3.0
    scene_downsample: int = 2
    mask_erode_px: int = 1
    depth_band_m: float = 0.15
    min_mask_pixels: int = 20
    weight_threshold: float = 0.5
    scene_block_count: int = 1000
    target_block_count: int = 256


def _new_grid(voxel: float, block_count: int) -> VoxelBlockGrid:
    return o3d.t.geometry.VoxelBlockGrid(
        attr_names=("tsdf", "weight", "color"),
        attr_dtypes=(o3c.float32, o3c.float32, o3c.float32),
        attr_channels=((1), (1), (3)),
        voxel_size=voxel,
        block_resolution=16,
        block_count=block_count,
        device=o3c.Device("CPU:0"),
    )


def _integrate(
    grid: VoxelBlockGrid,
    depth: np.ndarray,
    rgb: np.ndarray,
    K: np.ndarray,
    extrinsic: np.ndarray,
    max_depth: float,
    trunc_multiplier: float,
) -> bool:
    d = o3d.t.geometry.Image(o3c.Tensor(np.ascontiguousarray(depth, dtype=np.float32)))
    c = o3d.t.geometry.Image(o3c.Tensor(np.ascontiguousarray(rgb[..., :3], dtype=np.float32) / 255.0))
    Kt = o3c.Tensor(K, o3c.float64)
    Et = o3c.Tensor(np.ascontiguousarray(extrinsic), o3c.float64)
    try:
        blocks = grid.compute_unique_block_coordinates(
            d, Kt, Et, 1.0, max_depth, trunc_voxel_multiplier=trunc_multiplier
        )
        grid.integrate(blocks, d, c, Kt, Kt, Et, 1.0, max_depth, trunc_multiplier)
    except RuntimeError as err:
        # open3d refuses a frame none of whose pixels touches a block (e.g. all depth nearer than a
        # voxel): such a frame adds nothing, so it is skipped rather than failing the mapping skill
        if "No block is touched" not in str(err):
            raise
        return False
    return True


def _extract(grid: VoxelBlockGrid, weight_threshold: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    try:
        pcd = grid.extract_point_cloud(weight_threshold=weight_threshold)
    except RuntimeError:  # an empty grid
        return np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3))
    pts = pcd.point.positions.numpy().astype(float).reshape(-1, 3) if "positions" in pcd.point else np.zeros((0, 3))
    nrm = pcd.point.normals.numpy().astype(float).reshape(-1, 3) if "normals" in pcd.point else np.zeros_like(pts)
    col = pcd.point.colors.numpy().astype(float).reshape(-1, 3) if "colors" in pcd.point else np.zeros_like(pts)
    if len(nrm):
        nrm /= np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-12)
    # open3d's CPU hash map assigns blocks to buffer slots in the order its threads insert them, so
    # the same volume comes out in another point order from run to run (issue 12); each point's
    # value does not depend on that order. A canonical order (by x, then y, then z) makes everything
    # downstream that samples, sums or ranks the cloud a function of the data alone.
    if len(pts) > 1:
        order = np.lexsort((pts[:, 2], pts[:, 1], pts[:, 0]))
        pts, nrm, col = pts[order], nrm[order], col[order]
    return pts, nrm, col


class TargetMapper:
    """A target TSDF from masked depth plus a coarser scene TSDF (see the module doc).

    Args:
        settings: The volumes' resolutions and clean-ups (defaults: :class:`MapperSettings`).
    """

    def __init__(self, settings: MapperSettings | None = None) -> None:
        self.settings = settings or MapperSettings()
        self.reset()

    def reset(self) -> None:
        self._target = _new_grid(self.settings.target_voxel, self.settings.target_block_count)
        self._scene = _new_grid(self.settings.scene_voxel, self.settings.scene_block_count)
        self.view_directions: list[np.ndarray] = []
        self.view_centres: list[np.ndarray] = []
        self.target_pixels_total = 0
        self._target_cache: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self._scene_cache: dict[float | None, tuple[np.ndarray, np.ndarray]] = {}

    # ---- integration --------------------------------------------------------------------
    def target_depth(self, frame: CameraFrame, mask: np.ndarray) -> np.ndarray:
        """The depth image of the target's pixels only (0 elsewhere), after the clean-ups."""
        depth = np.nan_to_num(frame.depth.astype(np.float32), nan=0.0, posinf=0.0, neginf=0.0)
        m = np.asarray(mask, bool)
        if self.settings.mask_erode_px > 0:
            k = 2 * self.settings.mask_erode_px + 1
            eroded = cv2.erode(m.astype(np.uint8), np.ones((k, k), np.uint8)).astype(bool)
            if np.count_nonzero(eroded) * 2 >= np.count_nonzero(m):
                m = eroded
        valid = m & (depth > 0) & (depth <= self.settings.target_max_depth)
        if valid.any():
            med = float(np.median(depth[valid]))
            valid &= np.abs(depth - med) <= self.settings.depth_band_m
        return np.where(valid, depth, 0.0).astype(np.float32)

    def integrate(self, frame: CameraFrame, mask: np.ndarray | None, scene: bool = True) -> IntegrationReport:
        """Integrate one frame: the target from ``mask`` (None: no target this frame) and, when
        ``scene``, all depth into the scene volume."""
        extrinsic = np.linalg.inv(frame.T_map_camera)
        n_target = 0
        if mask is not None:
            tdepth = self.target_depth(frame, mask)
            n_target = int(np.count_nonzero(tdepth))
            if n_target >= self.settings.min_mask_pixels and _integrate(
                self._target,
                tdepth,
                frame.rgb,
                frame.intrinsics.matrix(),
                extrinsic,
                self.settings.target_max_depth,
                self.settings.target_trunc / self.settings.target_voxel,
            ):
                self._record_view(frame, tdepth)
                self.target_pixels_total += n_target
                self._target_cache = None
            else:
                n_target = 0
        n_scene = self.integrate_scene(frame, extrinsic) if scene else 0
        return IntegrationReport(n_target, n_scene)

    def integrate_scene(self, frame: CameraFrame, extrinsic: np.ndarray | None = None) -> int:
        s = max(1, int(self.settings.scene_downsample))
        depth = np.nan_to_num(frame.depth[::s, ::s].astype(np.float32), nan=0.0, posinf=0.0, neginf=0.0)
        depth[depth > self.settings.scene_max_depth] = 0.0
        n = int(np.count_nonzero(depth))
        if n == 0:
            return 0
        if extrinsic is None:
            extrinsic = np.linalg.inv(frame.T_map_camera)
        rgb = np.ascontiguousarray(frame.rgb[::s, ::s, :3])
        # Picking every s-th pixel maps old pixel s*u to new pixel u: f and c divide by s exactly.
        K = frame.intrinsics.matrix() / s
        K[2, 2] = 1.0
        _integrate(
            self._scene,
            depth,
            rgb,
            K,
            extrinsic,
            self.settings.scene_max_depth,
            self.settings.scene_trunc / self.settings.scene_voxel,
        )
        self._scene_cache = {}
        return n

    def _record_view(self, frame: CameraFrame, tdepth: np.ndarray) -> None:
        vv, uu = np.nonzero(tdepth)
        z = tdepth[vv, uu]
        intr = frame.intrinsics
        pts = np.stack([(uu - intr.cx) * z / intr.fx, (vv - intr.cy) * z / intr.fy, z], axis=1)
        centre_cam = np.median(pts, axis=0)
        centre = frame.T_map_camera[:3, :3] @ centre_cam + frame.T_map_camera[:3, 3]
        d = frame.T_map_camera[:3, 3] - centre
        self.view_directions.append(d / max(np.linalg.norm(d), 1e-9))
        self.view_centres.append(centre)

    # ---- outputs ------------------------------------------------------------------------
    def _target_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if self._target_cache is None:
            self._target_cache = _extract(self._target, self.settings.weight_threshold)
        return self._target_cache

    def target_cloud(self) -> tuple[np.ndarray, np.ndarray]:
        """The target's surface points ``(N, 3)`` and outward unit normals ``(N, 3)``, map frame."""
        pts, nrm, _ = self._target_arrays()
        return pts.copy(), nrm.copy()

    def target_colors(self) -> np.ndarray:
        """RGB colours in [0, 1] of :meth:`target_cloud`'s points."""
        return self._target_arrays()[2].copy()

    def scene_cloud(self, voxel: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """The scene's surface points and normals, voxel-downsampled (default: the scene voxel)."""
        voxel = self.settings.scene_voxel if voxel is None else voxel
        if voxel not in self._scene_cache:
            pts, nrm, _ = _extract(self._scene, self.settings.weight_threshold)
            if voxel > self.settings.scene_voxel and len(pts):
                pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
                pcd.normals = o3d.utility.Vector3dVector(nrm)
                pcd = pcd.voxel_down_sample(voxel)
                pts, nrm = np.asarray(pcd.points), np.asarray(pcd.normals)
                nrm = nrm / np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-12)
            self._scene_cache[voxel] = (pts, nrm)
        pts, nrm = self._scene_cache[voxel]
        return pts.copy(), nrm.copy()

    def observed_surface(self) -> SurfaceStats:
        pts, nrm, _ = self._target_arrays()
        dirs = np.asarray(self.view_directions).reshape(-1, 3)
        if len(dirs) >= 2:
            cos = np.clip(dirs @ dirs.T, -1.0, 1.0)
            spread = float(np.degrees(np.arccos(cos.min())))
        else:
            spread = 0.0
        if len(nrm):
            nearest = np.argmax(nrm @ _COVERAGE_DIRECTIONS.T, axis=1)
            counts = np.bincount(nearest, minlength=len(_COVERAGE_DIRECTIONS))
            coverage = float(np.mean(counts >= 3))
            lo, hi = pts.min(axis=0), pts.max(axis=0)
            extent, centre = hi - lo, 0.5 * (hi + lo)
        else:
            coverage, extent, centre = 0.0, np.zeros(3), np.full(3, np.nan)
        return SurfaceStats(len(pts), len(dirs), spread, coverage, extent, centre)

    def sufficient(
        self,
        min_points: int = 300,
        min_views: int = 3,
        min_view_angle_spread_deg: float = 15.0,
        min_normal_coverage: float = 0.0,
    ) -> bool:
        """Whether enough of the target is seen to grasp it (criterion in the module doc)."""
        s = self.observed_surface()
        return (
            s.points >= min_points
            and s.views >= min_views
            and s.view_spread_deg >= min_view_angle_spread_deg
            and s.normal_coverage >= min_normal_coverage
        )
