"""The robot's own 3-D collision model: an occupancy voxel map from the head camera's depth.

Used by the ``perceived_scene`` realism step (``--sensing``, docs/robot.md "Sensing"): arm plans and
collision checks run against what the robot has seen, not against a copy of the true world.

Each voxel (2 cm) is *unknown* until a depth ray reaches it, then holds a log-odds of occupancy in an
``int8`` array (unknown is the sentinel ``-128``): a ray's free samples (every half voxel, stopping a
voxel short of the return) lower it by ``l_miss``, its return raises it by ``l_hit``; each voxel is
updated at most once per frame (NumPy's buffered fancy-index assignment). A voxel is occupied when its
log-odds is above 0. The robot's own body is filtered out: returns within a voxel of the robot's body
points (its kinematic model at the frame's time) carve free space only, and the voxels the body fills
are free (nothing else can be there). :meth:`VoxelScene.snapshot` freezes the map for a collision
check; :meth:`VoxelSnapshot.state` tells free / unknown / occupied for points (floor and ceiling:
free; outside the mapped area: unknown).

This is the projective occupancy mapping of OctoMap (Hornung et al., Autonomous Robots 2013) on a
dense, growing grid: the manipulation area is a few metres across, and NumPy's vectorised ray
sampling is faster in Python than an octree's per-ray insertion.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: The state codes of :meth:`VoxelSnapshot.state`.
FREE, UNKNOWN, OCCUPIED = 0, 1, 2
_UNSEEN = -128


class VoxelSnapshot:
    """A frozen copy of the map's states, for many fast look-ups (:meth:`state`).

    Args:
        codes: (nx, ny, nz) FREE / UNKNOWN / OCCUPIED.
        origin: The map-frame position of voxel (0, 0, 0)'s corner.
        voxel: The voxel size (m).
        floor_z: Points below this are on the (known, flat) floor's side: free.
    """

    def __init__(self, codes: np.ndarray, origin: np.ndarray, voxel: float, floor_z: float) -> None:
        self.origin, self.voxel, self.floor_z = np.asarray(origin, float), float(voxel), float(floor_z)
        self.shape = codes.shape
        # one voxel of UNKNOWN around the grid (FREE above it: nothing there is in reach), so that a
        # look-up clips its indices instead of testing them
        padded = np.full((codes.shape[0] + 2, codes.shape[1] + 2, codes.shape[2] + 2), UNKNOWN, np.uint8)
        padded[1:-1, 1:-1, 1:-1] = codes
        padded[:, :, -1] = FREE
        self._padded = padded
        self._hi = np.array(padded.shape) - 1

    def state(self, points: np.ndarray) -> np.ndarray:
        """The code of the voxel under each point (``(N, 3)`` map frame)."""
        pts = np.asarray(points, float).reshape(-1, 3)
        idx = np.floor((pts - self.origin) * (1.0 / self.voxel)).astype(np.int64) + 1
        np.clip(idx, 0, self._hi, out=idx)
        out = self._padded[idx[:, 0], idx[:, 1], idx[:, 2]]
        out[pts[:, 2] < self.floor_z] = FREE
        return out


@dataclass(frozen=True)
class VoxelSceneSettings:
    """The map's resolution, extent and log-odds model (see the module doc).

    Attributes:
        voxel: Voxel size (m).
        z_max: Height of the mapped volume (m); above it is free (the robot cannot reach it).
        floor_z: Points lower than this are the floor's (free for checks, never integrated).
        max_range: Depth returns farther than this are not used; rays carve free space up to it.
        stride: Use every ``stride``-th pixel in each direction.
        l_hit, l_miss: Log-odds steps of a return and of a ray passing through (int8 units).
        l_min, l_max: Clamp of the log-odds.
        grow_margin: Margin (m) added around readings that fall outside the grid.
    """

    voxel: float = 0.02
    z_max: float = 1.5
    floor_z: float = 0.03
    max_range: float = 2.0
    stride: int = 4
    l_hit: int = 4
    l_miss: int = -1
    l_min: int = -6
    l_max: int = 12
    grow_margin: float = 1.0


class VoxelScene:
    """An occupancy voxel map the head camera's depth frames build (see the module doc).

    Args:
        settings: Resolution, extent and log-odds model (defaults: :class:`VoxelSceneSettings`).
    """

    def __init__(self, settings: VoxelSceneSettings | None = None) -> None:
        cfg = settings or VoxelSceneSettings()
        self.voxel = float(cfg.voxel)
        self.z_max, self.floor_z = float(cfg.z_max), float(cfg.floor_z)
        self.max_range, self.stride = float(cfg.max_range), int(cfg.stride)
        self.l_hit, self.l_miss, self.l_min, self.l_max = (
            int(cfg.l_hit),
            int(cfg.l_miss),
            int(cfg.l_min),
            int(cfg.l_max),
        )
        self.grow_margin = float(cfg.grow_margin)
        self.origin = np.zeros(3)
        self._lo = np.full((0, 0, int(math.ceil(self.z_max / self.voxel))), _UNSEEN, np.int8)
        #: Number of frames integrated.
        self.frames = 0

    # ---- geometry ---------------------------------------------------------------------------
    @property
    def shape(self) -> tuple[int, int, int]:
        return tuple(int(s) for s in self._lo.shape)  # type: ignore[return-value]

    def _ensure(self, lo_xy: np.ndarray, hi_xy: np.ndarray) -> None:
        """Grow the grid (x, y) so that it holds the box ``lo_xy .. hi_xy``."""
        v, nx, ny = self.voxel, self._lo.shape[0], self._lo.shape[1]
        if nx and ny:
            cur_lo = self.origin[:2]
            cur_hi = cur_lo + np.array([nx, ny]) * v
            if np.all(lo_xy >= cur_lo) and np.all(hi_xy <= cur_hi):
                return
            new_lo = np.minimum(cur_lo, np.floor((lo_xy - self.grow_margin - cur_lo) / v) * v + cur_lo)
            new_hi = np.maximum(cur_hi, hi_xy + self.grow_margin)
        else:
            new_lo = np.floor((lo_xy - self.grow_margin) / v) * v
            new_hi = hi_xy + self.grow_margin
        size = np.ceil((new_hi - new_lo) / v - 1e-9).astype(int)
        grid = np.full((size[0], size[1], self._lo.shape[2]), _UNSEEN, np.int8)
        if nx and ny:
            off = np.round((self.origin[:2] - new_lo) / v).astype(int)
            grid[off[0] : off[0] + nx, off[1] : off[1] + ny] = self._lo
        self._lo = grid
        self.origin = np.array([new_lo[0], new_lo[1], 0.0])

    def _flat(self, points: np.ndarray, in_voxels: bool = False) -> np.ndarray:
        """Flat indices of the voxels under points (map frame, or voxel units) inside the grid (others dropped)."""
        v = points if in_voxels else (points - self.origin) * (1.0 / self.voxel)
        idx = np.floor(v).astype(np.int64)
        inside = (idx.astype(np.uint64) < np.array(self._lo.shape, np.uint64)).all(axis=1)
        idx = idx[inside]
        nx, ny, nz = self._lo.shape
        return (idx[:, 0] * ny + idx[:, 1]) * nz + idx[:, 2]

    def _update(self, flat: np.ndarray, step: int) -> None:
        cur = self._lo.reshape(-1)[flat].astype(np.int16)
        cur[cur == _UNSEEN] = 0
        self._lo.reshape(-1)[flat] = np.clip(cur + step, self.l_min, self.l_max).astype(np.int8)

    # ---- updates ----------------------------------------------------------------------------
    def integrate(
        self,
        depth: np.ndarray,
        intrinsics: np.ndarray,
        T_map_camera: np.ndarray,
        robot_points: np.ndarray | None = None,
    ) -> int:
        """Integrate one depth image (metres, NaN invalid; optical frame z forward); returns the rays used.

        Args:
            depth: (H, W) depth in metres.
            intrinsics: 3x3 camera matrix of that image.
            T_map_camera: the optical frame's pose in the map (the pose the robot knows).
            robot_points: the robot's own body (and what it holds), map frame: returns near them are
                not obstacles, and the voxels they fill are free.
        """
        s = self.stride
        d = np.asarray(depth, float)[::s, ::s]
        vs, us = np.mgrid[0 : depth.shape[0] : s, 0 : depth.shape[1] : s]
        K = np.asarray(intrinsics, float)
        ok = np.isfinite(d) & (d > 0.0)
        u, v, z = us[ok].astype(float), vs[ok].astype(float), d[ok]
        rays = np.stack([(u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1], np.ones_like(u)], axis=1)
        norm = np.linalg.norm(rays, axis=1)
        length = z * norm
        hit = length <= self.max_range
        length = np.minimum(length, self.max_range)
        dirs = rays / norm[:, None]
        R, t = np.asarray(T_map_camera, float)[:3, :3], np.asarray(T_map_camera, float)[:3, 3]
        dirs_map = dirs @ R.T
        ends = t + dirs_map * length[:, None]
        span = np.vstack([ends[:, :2], t[None, :2]])
        self._ensure(span.min(axis=0), span.max(axis=0))
        # free samples every 0.75 voxel, a voxel short of the return; in voxel units, float32
        step = 0.75
        free_len = (np.where(hit, np.maximum(length - self.voxel, 0.0), length) / self.voxel).astype(np.float32)
        along = np.arange(0.0, float(free_len.max(initial=0.0)), step, dtype=np.float32)
        if len(along):
            t_v = ((t - self.origin) / self.voxel).astype(np.float32)
            samples = t_v + dirs_map.astype(np.float32)[:, None, :] * along[None, :, None]
            samples = samples[along[None, :] < free_len[:, None]]
            self._update(self._flat(samples, in_voxels=True), self.l_miss)
        hits = ends[hit]
        hits = hits[hits[:, 2] >= self.floor_z]
        flat_hits = self._flat(hits)
        if robot_points is not None and len(robot_points):
            body = self._flat(np.asarray(robot_points, float).reshape(-1, 3))
            near_body = _dilate(body, self._lo.shape)
            flat_hits = flat_hits[~np.isin(flat_hits, near_body)]
            self._lo.reshape(-1)[body] = self.l_min
        self._update(flat_hits, self.l_hit)
        self.frames += 1
        return int(len(z))

    def mark_free(self, points: np.ndarray) -> None:
        """The voxels under these points are free (the robot's body is there now)."""
        pts = np.asarray(points, float).reshape(-1, 3)
        if len(pts) == 0:
            return
        self._ensure(pts[:, :2].min(axis=0), pts[:, :2].max(axis=0))
        self._lo.reshape(-1)[self._flat(pts)] = self.l_min

    # ---- reading ----------------------------------------------------------------------------
    def snapshot(self) -> VoxelSnapshot:
        """The map's states now, frozen (the map goes on changing; the snapshot does not)."""
        codes = np.where(self._lo == _UNSEEN, UNKNOWN, np.where(self._lo > 0, OCCUPIED, FREE)).astype(np.uint8)
        return VoxelSnapshot(codes, self.origin.copy(), self.voxel, self.floor_z)

    def counts(self) -> dict[str, int]:
        """How many voxels are free, occupied and unknown (in the grid)."""
        seen = self._lo != _UNSEEN
        occupied = int(np.count_nonzero(self._lo[seen] > 0))
        return {"free": int(np.count_nonzero(seen)) - occupied, "occupied": occupied, "unknown": int((~seen).sum())}


def _dilate(flat: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    """Flat indices of the voxels within one voxel (26-neighbourhood) of ``flat``'s."""
    if len(flat) == 0:
        return flat
    idx = np.stack(np.unravel_index(np.unique(flat), shape), axis=1)
    offsets = np.stack(np.meshgrid(*[np.arange(-1, 2)] * 3, indexing="ij"), axis=-1).reshape(-1, 3)
    near = (idx[:, None, :] + offsets[None, :, :]).reshape(-1, 3)
    inside = np.all((near >= 0) & (near < np.array(shape)), axis=1)
    near = near[inside]
    return np.unique(np.ravel_multi_index((near[:, 0], near[:, 1], near[:, 2]), shape))
