"""A 2-D log-odds occupancy grid from the base laser and the head's depth camera.

Layout: ``grid[row, col]``; ``row`` grows along map +y, ``col`` along map +x; ``origin`` is the
map position of cell (0, 0)'s lower-left corner. ``world_to_cell`` returns ``(row, col)``,
``cell_to_world`` the cell centre ``(x, y)``. Planners take the plain arrays plus ``resolution``
and ``origin``.

Sensor models (log-odds ``L = log(p / (1 - p))``, clamped to ``[l_min, l_max]``):

- Laser: every beam marks the cells it passes free (``l_free``) and its end cell occupied
  (``l_occ``); a beam with no return (inf or >= range_max) clears up to ``max_free_range``. Rays
  are sampled every half cell, vectorised over all beams; each cell is updated at most once per
  scan.
- Depth camera: valid depths within ``depth_max_range`` are lifted to the map frame; points higher
  than ``obstacle_min_height`` and lower than ``obstacle_max_height`` (the robot's height) are
  obstacles, points within ``floor_tolerance`` of the floor are free floor. This sees what the
  laser's plane misses: table tops, chair seats.

The two sensors write separate layers, fused so that occupied evidence wins: ``L = max(L_laser,
L_depth)`` where either is positive, else ``min(L_laser, L_depth)``. A laser beam that passes
between a table's legs thus does not erase the table top the camera saw.

States: occupied ``L >= occ_threshold``, free ``L <= free_threshold``, unknown otherwise.

The grid starts from ``bounds`` and grows (in ``grow_margin_m`` steps, by whole cells, so cell
centres never move) when a sensor reading falls outside it.
"""

from __future__ import annotations

import math

import numpy as np

from capermoma_bt.lazy_modules import lazy_module
from capermoma_bt.robot.hsrb_model import NAV_INFLATION, NAV_ROBOT_RADIUS
from capermoma_bt.robot.interface import CameraFrame, LaserScan

cv2 = lazy_module("cv2")


def disk_kernel(radius_cells: float) -> np.ndarray:
    """A uint8 disk structuring element: cells whose centre is within ``radius_cells``."""
    r = int(math.ceil(radius_cells))
    yy, xx = np.mgrid[-r : r + 1, -r : r + 1]
    return ((xx * xx + yy * yy) <= radius_cells * radius_cells + 1e-9).astype(np.uint8)


def inflate_mask(mask: np.ndarray, radius_m: float, resolution: float) -> np.ndarray:
    """Dilate a bool mask by a disk of ``radius_m``."""
    if radius_m <= 0:
        return mask.copy()
    kernel = disk_kernel(radius_m / resolution)
    return cv2.dilate(mask.astype(np.uint8), kernel).astype(bool)


class OccupancyGrid:
    """Log-odds occupancy grid (see the module doc for layout and sensor models).

    Args:
        resolution: Cell size (m).
        bounds: Initial ``(xmin, ymin, xmax, ymax)`` in the map frame (m).
        grow: Whether readings outside the bounds grow the grid (else they are dropped).
        l_occ, l_free: Log-odds increments of a hit and of a pass-through.
        l_min, l_max: Clamp of the log-odds.
        occ_threshold, free_threshold: Log-odds thresholds of the occupied and free states.
        max_free_range: A laser beam with no return clears this far (m).
        depth_max_range: Depth pixels farther than this are not used (m).
        obstacle_min_height, obstacle_max_height: Height band (m) of depth obstacles.
        floor_tolerance: Depth points with ``|z| <=`` this are floor (m).
        grow_margin_m: Extra margin added when the grid grows (m).
    """

    def __init__(
        self,
        resolution: float = 0.05,
        bounds: tuple[float, float, float, float] = (-12.0, -12.0, 12.0, 12.0),
        grow: bool = True,
        l_occ: float = 0.85,
        l_free: float = -0.4,
        l_min: float = -4.0,
        l_max: float = 4.0,
        occ_threshold: float = 0.6,
        free_threshold: float = -0.3,
        max_free_range: float = 6.0,
        depth_max_range: float = 4.0,
        obstacle_min_height: float = 0.05,
        obstacle_max_height: float = 1.40,
        floor_tolerance: float = 0.03,
        grow_margin_m: float = 4.0,
    ) -> None:
        self.resolution = float(resolution)
        xmin, ymin, xmax, ymax = bounds
        self.origin = np.array([xmin, ymin], float)
        rows = int(math.ceil((ymax - ymin) / resolution))
        cols = int(math.ceil((xmax - xmin) / resolution))
        self._laser = np.zeros((rows, cols), np.float32)
        self._depth = np.zeros((rows, cols), np.float32)
        self.grow = grow
        self.l_occ, self.l_free, self.l_min, self.l_max = l_occ, l_free, l_min, l_max
        self.occ_threshold, self.free_threshold = occ_threshold, free_threshold
        self.max_free_range, self.depth_max_range = max_free_range, depth_max_range
        self.obstacle_min_height, self.obstacle_max_height = obstacle_min_height, obstacle_max_height
        self.floor_tolerance, self.grow_margin_m = floor_tolerance, grow_margin_m
        #: Incremented on every update, so planners can tell when to replan.
        self.version = 0

    # ---- geometry -----------------------------------------------------------------------
    @property
    def shape(self) -> tuple[int, int]:
        return self._laser.shape

    def bounds(self) -> tuple[float, float, float, float]:
        rows, cols = self.shape
        return (
            float(self.origin[0]),
            float(self.origin[1]),
            float(self.origin[0] + cols * self.resolution),
            float(self.origin[1] + rows * self.resolution),
        )

    def world_to_cell(self, xy) -> np.ndarray:
        """Map ``(..., 2)`` positions ``(x, y)`` to integer cells ``(..., 2)`` as ``(row, col)``."""
        xy = np.asarray(xy, float)
        col = np.floor((xy[..., 0] - self.origin[0]) / self.resolution).astype(np.int64)
        row = np.floor((xy[..., 1] - self.origin[1]) / self.resolution).astype(np.int64)
        return np.stack([row, col], axis=-1)

    def cell_to_world(self, rc) -> np.ndarray:
        """Cell centres ``(..., 2)`` as ``(x, y)`` from cells ``(..., 2)`` as ``(row, col)``."""
        rc = np.asarray(rc, float)
        x = self.origin[0] + (rc[..., 1] + 0.5) * self.resolution
        y = self.origin[1] + (rc[..., 0] + 0.5) * self.resolution
        return np.stack([x, y], axis=-1)

    def in_grid(self, rc: np.ndarray) -> np.ndarray:
        rows, cols = self.shape
        return (rc[..., 0] >= 0) & (rc[..., 0] < rows) & (rc[..., 1] >= 0) & (rc[..., 1] < cols)

    def ensure_contains(self, xmin: float, ymin: float, xmax: float, ymax: float) -> bool:
        """Grow the grid so the box fits (when ``grow``); True when it grew."""
        if not self.grow:
            return False
        bx0, by0, bx1, by1 = self.bounds()
        if xmin >= bx0 and ymin >= by0 and xmax <= bx1 and ymax <= by1:
            return False
        m, res = self.grow_margin_m, self.resolution
        add_left = int(math.ceil(max(0.0, bx0 - xmin + m) / res)) if xmin < bx0 else 0
        add_down = int(math.ceil(max(0.0, by0 - ymin + m) / res)) if ymin < by0 else 0
        add_right = int(math.ceil(max(0.0, xmax - bx1 + m) / res)) if xmax > bx1 else 0
        add_up = int(math.ceil(max(0.0, ymax - by1 + m) / res)) if ymax > by1 else 0
        pad = ((add_down, add_up), (add_left, add_right))
        self._laser = np.pad(self._laser, pad)
        self._depth = np.pad(self._depth, pad)
        self.origin = self.origin - np.array([add_left * res, add_down * res])
        return True

    # ---- updates ------------------------------------------------------------------------
    def _flat_index(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Flat cell indices of map points, the points outside the grid dropped."""
        rows, cols = self.shape
        col = np.floor((x - self.origin[0]) * (1.0 / self.resolution)).astype(np.int64)
        row = np.floor((y - self.origin[1]) * (1.0 / self.resolution)).astype(np.int64)
        ok = (row >= 0) & (row < rows) & (col >= 0) & (col < cols)
        if ok.all():
            return row * cols + col
        return row[ok] * cols + col[ok]

    def _add(self, layer: np.ndarray, free_idx: np.ndarray, occ_idx: np.ndarray) -> None:
        """Each listed cell updated once per reading; occupied beats free within one reading."""
        flat = layer.reshape(-1)
        occ = np.zeros(flat.size, bool)
        occ[occ_idx] = True
        if free_idx.size:
            touched = np.zeros(flat.size, bool)
            touched[free_idx] = True
            touched &= ~occ
            idx = np.flatnonzero(touched)
            flat[idx] = np.maximum(flat[idx] + self.l_free, self.l_min)
        idx = np.flatnonzero(occ) if occ_idx.size else occ_idx
        flat[idx] = np.minimum(flat[idx] + self.l_occ, self.l_max)
        self.version += 1

    def update_scan(self, scan: LaserScan) -> None:
        """Ray-trace one laser scan into the laser layer."""
        ranges = np.asarray(scan.ranges, float)
        angles = scan.angles()
        hit = np.isfinite(ranges) & (ranges < scan.range_max) & (ranges > 0)
        length = np.where(hit, ranges, min(self.max_free_range, scan.range_max))
        T = scan.T_map_laser
        ox, oy = float(T[0, 3]), float(T[1, 3])
        dirs = (T[:2, :2] @ np.stack([np.cos(angles), np.sin(angles)])).T  # (B, 2) map frame
        ends = np.array([ox, oy]) + dirs * length[:, None]
        self.ensure_contains(
            min(ends[:, 0].min(), ox), min(ends[:, 1].min(), oy), max(ends[:, 0].max(), ox), max(ends[:, 1].max(), oy)
        )
        step = 0.5 * self.resolution
        # Free samples stop half a cell short of a hit, so the hit cell is not cleared.
        free_len = np.where(hit, np.maximum(length - step, 0.0), length)
        counts = np.ceil(free_len / step).astype(np.int64)
        total = int(counts.sum())
        if total:
            beam = np.repeat(np.arange(len(counts)), counts)
            starts = np.repeat(np.cumsum(counts) - counts, counts)
            t = ((np.arange(total) - starts) * step).astype(np.float32)
            free_idx = self._flat_index(
                ox + dirs[beam, 0].astype(np.float32) * t, oy + dirs[beam, 1].astype(np.float32) * t
            )
        else:
            free_idx = np.zeros(0, np.int64)
        occ_idx = self._flat_index(ends[hit, 0], ends[hit, 1])
        self._add(self._laser, free_idx, occ_idx)

    def update_depth(self, frame: CameraFrame, stride: int = 1) -> None:
        """Project one depth image into the depth layer (obstacles and free floor)."""
        depth = frame.depth[::stride, ::stride]
        intr = frame.intrinsics
        h, w = frame.depth.shape
        u = np.arange(0, w, stride, dtype=np.float32)
        v = np.arange(0, h, stride, dtype=np.float32)
        ok = np.isfinite(depth) & (depth > 0) & (depth <= self.depth_max_range)
        vv, uu = np.nonzero(ok)
        z = depth[vv, uu].astype(np.float32)
        x = (u[uu] - intr.cx) * z / intr.fx
        y = (v[vv] - intr.cy) * z / intr.fy
        T = frame.T_map_camera.astype(np.float32)
        px = T[0, 0] * x + T[0, 1] * y + T[0, 2] * z + T[0, 3]
        py = T[1, 0] * x + T[1, 1] * y + T[1, 2] * z + T[1, 3]
        pz = T[2, 0] * x + T[2, 1] * y + T[2, 2] * z + T[2, 3]
        if px.size == 0:
            return
        self.ensure_contains(float(px.min()), float(py.min()), float(px.max()), float(py.max()))
        obstacle = (pz > self.obstacle_min_height) & (pz < self.obstacle_max_height)
        floor = np.abs(pz) <= self.floor_tolerance
        self._add(self._depth, self._flat_index(px[floor], py[floor]), self._flat_index(px[obstacle], py[obstacle]))

    def clear_disk(self, x: float, y: float, radius: float) -> None:
        """Mark a disk free in both layers (the robot's own footprint is never an obstacle)."""
        rc = self.world_to_cell(np.array([x, y]))
        r = int(math.ceil(radius / self.resolution))
        rows, cols = self.shape
        r0, r1 = max(rc[0] - r, 0), min(rc[0] + r + 1, rows)
        c0, c1 = max(rc[1] - r, 0), min(rc[1] + r + 1, cols)
        if r0 >= r1 or c0 >= c1:
            return
        centres = self.cell_to_world(np.stack(list(np.mgrid[r0:r1, c0:c1]), axis=-1))
        inside = np.hypot(centres[..., 0] - x, centres[..., 1] - y) <= radius
        for layer in (self._laser, self._depth):
            sub = layer[r0:r1, c0:c1]
            sub[inside] = np.minimum(sub[inside], self.free_threshold - 0.1)
        self.version += 1

    # ---- read-outs ------------------------------------------------------------------------
    def log_odds(self) -> np.ndarray:
        """Fused log-odds (occupied evidence wins, see the module doc)."""
        hi = np.maximum(self._laser, self._depth)
        lo = np.minimum(self._laser, self._depth)
        return np.where(hi > 0, hi, lo)

    def probabilities(self) -> np.ndarray:
        return 1.0 / (1.0 + np.exp(-self.log_odds()))

    def occupied(self) -> np.ndarray:
        return self.log_odds() >= self.occ_threshold

    def free(self) -> np.ndarray:
        return self.log_odds() <= self.free_threshold

    def unknown(self) -> np.ndarray:
        L = self.log_odds()
        return (L > self.free_threshold) & (L < self.occ_threshold)

    def inflate(self, radius_m: float) -> np.ndarray:
        """Occupied cells dilated by a disk of ``radius_m``: the cells a robot centre may not enter."""
        return inflate_mask(self.occupied(), radius_m, self.resolution)

    def plan_blocked(
        self, robot_radius: float = NAV_ROBOT_RADIUS, inflation: float = NAV_INFLATION, unknown_is_blocked: bool = False
    ) -> np.ndarray:
        """Cells a planner must avoid: occupied inflated by ``robot_radius + inflation``, plus
        (when asked) unknown cells, not inflated, so the robot can still drive up to a frontier."""
        blocked = self.inflate(robot_radius + inflation)
        if unknown_is_blocked:
            blocked |= self.unknown()
        return blocked

    def to_image(self) -> np.ndarray:
        """A uint8 image for display: free 255, unknown 128, occupied 0; +y up (rows flipped)."""
        img = np.full(self.shape, 128, np.uint8)
        img[self.free()] = 255
        img[self.occupied()] = 0
        return img[::-1].copy()
