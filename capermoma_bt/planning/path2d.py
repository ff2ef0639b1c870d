"""A base path on the map, and the blocked grid it is checked against.

Grid convention (shared with the mapping package): ``blocked`` is an ``(H, W)`` bool array,
``blocked[iy, ix]`` is the cell covering ``x in [x0 + ix * res, x0 + (ix + 1) * res)`` and
``y in [y0 + iy * res, ...)``, where ``origin_xy = (x0, y0)`` is the outer corner of cell
(0, 0). Everything outside the grid is blocked.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Path2D:
    """A polyline for the base, map frame.

    Attributes:
        points: (N, 2) waypoints, N >= 2; the first is the requested start.
        escape_length: length of the leading part that runs through blocked cells (the way out
            when the start lay inside the inflated area); 0 otherwise.
    """

    points: np.ndarray
    escape_length: float = 0.0

    def __post_init__(self) -> None:
        pts = np.asarray(self.points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 2:
            raise ValueError("Path2D needs at least two (x, y) points")
        object.__setattr__(self, "points", pts)

    @property
    def cumulative(self) -> np.ndarray:
        """Arc length at each waypoint, (N,)."""
        seg = np.linalg.norm(np.diff(self.points, axis=0), axis=1)
        return np.concatenate([[0.0], np.cumsum(seg)])

    def length(self) -> float:
        return float(self.cumulative[-1])

    @property
    def start(self) -> np.ndarray:
        return self.points[0]

    @property
    def goal(self) -> np.ndarray:
        return self.points[-1]

    def point_at(self, s: float) -> np.ndarray:
        """The point at arc length ``s`` (clamped to the path)."""
        cum = self.cumulative
        s = float(np.clip(s, 0.0, cum[-1]))
        i = int(np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(cum) - 2))
        span = cum[i + 1] - cum[i]
        t = 0.0 if span <= 0.0 else (s - cum[i]) / span
        return self.points[i] + t * (self.points[i + 1] - self.points[i])

    def tangent_at(self, s: float) -> np.ndarray:
        """Unit direction of travel at arc length ``s``."""
        cum = self.cumulative
        s = float(np.clip(s, 0.0, cum[-1]))
        i = int(np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(cum) - 2))
        # skip zero-length segments
        for j in list(range(i, len(cum) - 1)) + list(range(i - 1, -1, -1)):
            d = self.points[j + 1] - self.points[j]
            n = float(np.linalg.norm(d))
            if n > 1e-12:
                return d / n
        return np.array([1.0, 0.0])

    def project(self, xy: np.ndarray, s_min: float = 0.0, s_max: float = math.inf) -> float:
        """Arc length of the point of the path nearest to ``xy``, searched within [s_min, s_max]."""
        pts, cum = self.points, self.cumulative
        s_min, s_max = max(s_min, 0.0), min(s_max, float(cum[-1]))
        if s_max <= s_min:
            return s_min
        a, d = pts[:-1], np.diff(pts, axis=0)
        seg_len = np.diff(cum)
        # each segment's parameter range inside the window; segments outside it drop out
        t_lo = np.clip((s_min - cum[:-1]) / np.maximum(seg_len, 1e-12), 0.0, 1.0)
        t_hi = np.clip((s_max - cum[:-1]) / np.maximum(seg_len, 1e-12), 0.0, 1.0)
        usable = (cum[:-1] <= s_max) & (cum[1:] >= s_min)
        t = np.einsum("ij,ij->i", np.asarray(xy, dtype=float) - a, d) / np.maximum(seg_len**2, 1e-18)
        t = np.clip(t, t_lo, t_hi)
        dist = np.linalg.norm(a + t[:, None] * d - np.asarray(xy, dtype=float), axis=1)
        dist[~usable] = np.inf
        k = int(np.argmin(dist))
        if not np.isfinite(dist[k]):
            return s_min
        return float(cum[k] + t[k] * seg_len[k])

    def sample(self, step: float) -> np.ndarray:
        """Points every ``step`` metres along the path, both ends included, (M, 2)."""
        total = self.length()
        n = max(int(math.ceil(total / max(step, 1e-6))), 1)
        return np.array([self.point_at(v) for v in np.linspace(0.0, total, n + 1)])


# ------------------------------------------------------------------------------- grid helpers
class GridChecker:
    """The blocked array with its geometry; point and segment checks, vectorised."""

    def __init__(self, blocked: np.ndarray, resolution: float, origin_xy: Sequence[float]) -> None:
        blocked = np.asarray(blocked, dtype=bool)
        if blocked.ndim != 2 or blocked.size == 0:
            raise ValueError(f"blocked must be a non-empty (H, W) array, got shape {blocked.shape}")
        if not resolution > 0.0:
            raise ValueError(f"resolution must be positive, got {resolution}")
        self.blocked = blocked
        self.res = float(resolution)
        self.x0, self.y0 = float(origin_xy[0]), float(origin_xy[1])
        self.h, self.w = blocked.shape

    def cell(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        ix = np.floor((xy[:, 0] - self.x0) / self.res).astype(np.int64)
        iy = np.floor((xy[:, 1] - self.y0) / self.res).astype(np.int64)
        return iy, ix

    def center(self, iy: int, ix: int) -> np.ndarray:
        return np.array([self.x0 + (ix + 0.5) * self.res, self.y0 + (iy + 0.5) * self.res])

    def blocked_at(self, xy: np.ndarray) -> np.ndarray:
        """Bool per point; off-grid counts as blocked."""
        iy, ix = self.cell(xy)
        inside = (iy >= 0) & (iy < self.h) & (ix >= 0) & (ix < self.w)
        out = np.ones(len(iy), dtype=bool)
        out[inside] = self.blocked[iy[inside], ix[inside]]
        return out

    def free_point(self, x: float, y: float) -> bool:
        ix = math.floor((x - self.x0) / self.res)
        iy = math.floor((y - self.y0) / self.res)
        if ix < 0 or iy < 0 or ix >= self.w or iy >= self.h:
            return False
        return not self.blocked[iy, ix]

    def segment_free(self, a: np.ndarray, b: np.ndarray) -> bool:
        """Whether the segment a-b stays in free cells (checked every half cell)."""
        n = max(int(math.ceil(float(np.linalg.norm(b - a)) / (0.5 * self.res))), 1)
        t = np.linspace(0.0, 1.0, n + 1)[:, None]
        return not bool(np.any(self.blocked_at(a + t * (b - a))))

    def nearest_free(self, xy: np.ndarray, max_dist: float) -> np.ndarray | None:
        """Centre of the free cell nearest to ``xy`` within ``max_dist`` metres, or None."""
        iy, ix = (int(v[0]) for v in self.cell(xy))
        r = int(math.ceil(max_dist / self.res)) + 1
        y_lo, y_hi = max(iy - r, 0), min(iy + r + 1, self.h)
        x_lo, x_hi = max(ix - r, 0), min(ix + r + 1, self.w)
        if y_lo >= y_hi or x_lo >= x_hi:
            return None
        window = ~self.blocked[y_lo:y_hi, x_lo:x_hi]
        if not window.any():
            return None
        fy, fx = np.nonzero(window)
        centers = np.stack([self.x0 + (fx + x_lo + 0.5) * self.res, self.y0 + (fy + y_lo + 0.5) * self.res], 1)
        d = np.linalg.norm(centers - np.asarray(xy, dtype=float).reshape(2), axis=1)
        k = int(np.argmin(d))  # argmin takes the first minimum: row-major order, deterministic
        return centers[k] if d[k] <= max_dist else None
