"""A generated world's floor plan: rooms by binary splits, walls with doorways, and the plane geometry.

Part of the world generator (:mod:`capermoma_bt.sim.worldgen`): every draw comes from the
generator's random generator, so that a seed fixes the plan.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from capermoma_bt.geometry import rect_corners
from capermoma_bt.sim.world_spec import MIN_DOORWAY_WIDTH

WALL_T = 0.1
HALF_WALL = WALL_T / 2.0


class Retry(Exception):
    """This draw does not work out; draw again from the next sub-seed."""


def convex_overlap(a: np.ndarray, b: np.ndarray) -> bool:
    """Whether two convex polygons intersect (separating axis test)."""
    for poly in (a, b):
        edges = np.roll(poly, -1, axis=0) - poly
        for e in edges:
            n = np.array([-e[1], e[0]])
            pa, pb = a @ n, b @ n
            if pa.max() < pb.min() or pb.max() < pa.min():
                return False
    return True


def _point_segment(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    d = b - a
    t = float(np.clip((p - a) @ d / max(float(d @ d), 1e-12), 0.0, 1.0))
    return float(np.linalg.norm(p - (a + t * d)))


def poly_distance(a: np.ndarray, b: np.ndarray) -> float:
    """Distance between two convex polygons (0 when they intersect)."""
    if convex_overlap(a, b):
        return 0.0
    best = math.inf
    for p, q in ((a, b), (b, a)):
        for v in p:
            for i in range(len(q)):
                best = min(best, _point_segment(v, q[i], q[(i + 1) % len(q)]))
    return best


def rounded(v: float, nd: int = 3) -> float:
    """``v`` rounded to ``nd`` decimals, with no negative zero (the file writes what the layout used)."""
    out = round(float(v), nd)
    return 0.0 if out == 0.0 else out


@dataclass
class Room:
    name: str
    lo: tuple[float, float]
    hi: tuple[float, float]

    def interior(self) -> tuple[float, float, float, float]:
        return self.lo[0] + HALF_WALL, self.lo[1] + HALF_WALL, self.hi[0] - HALF_WALL, self.hi[1] - HALF_WALL

    def contains(self, p: Sequence[float]) -> bool:
        return self.lo[0] <= p[0] <= self.hi[0] and self.lo[1] <= p[1] <= self.hi[1]


@dataclass
class Wall:
    a: tuple[float, float]
    b: tuple[float, float]
    doorways: list[tuple[float, float]] = field(default_factory=list)  # (centre along the wall, width)

    def length(self) -> float:
        return math.dist(self.a, self.b)

    def solid_boxes(self) -> list[np.ndarray]:
        """The solid pieces between doorways as rectangles (corners), half a thickness past the ends."""
        a, b = np.array(self.a), np.array(self.b)
        L = self.length()
        u = (b - a) / L
        cuts = sorted((c - w / 2.0, c + w / 2.0) for c, w in self.doorways)
        pieces, s = [], 0.0
        for lo, hi in cuts:
            if lo > s + 1e-6:
                pieces.append((s, lo))
            s = max(s, hi)
        if L > s + 1e-6:
            pieces.append((s, L))
        out = []
        for s0, s1 in pieces:
            e0 = s0 - (HALF_WALL if s0 <= 1e-6 else 0.0)
            e1 = s1 + (HALF_WALL if s1 >= L - 1e-6 else 0.0)
            mid = a + u * (e0 + e1) / 2.0
            out.append(rect_corners(mid, (e1 - e0, WALL_T), math.atan2(u[1], u[0])))
        return out

    def door_zones(self, depth: float = 0.9) -> list[np.ndarray]:
        """Rectangles in front of and behind each doorway that furniture must keep clear."""
        a, b = np.array(self.a), np.array(self.b)
        u = (b - a) / self.length()
        yaw = math.atan2(u[1], u[0])
        return [rect_corners(a + u * c, (w + 0.3, 2.0 * depth + WALL_T), yaw) for c, w in self.doorways]


def floor_plan(rng: np.random.Generator, n_rooms: int, themes: Sequence[str]) -> tuple[list[Room], list[Wall]]:
    """Rooms (named by ``themes``) by binary splits of a rectangle, outer walls, split walls with one doorway each."""
    dims = {
        1: ((4.0, 6.5), (3.5, 5.5)),
        2: ((7.0, 10.0), (4.0, 6.0)),
        3: ((9.0, 12.0), (5.0, 7.0)),
        4: ((9.0, 12.0), (7.0, 9.0)),
    }[n_rooms]
    W = rounded(rng.uniform(*dims[0]), 1)
    H = rounded(rng.uniform(*dims[1]), 1)
    rects = [(0.0, 0.0, W, H)]
    splits: list[Wall] = []
    min_side = 3.0
    while len(rects) < n_rooms:
        rects.sort(key=lambda r: -(r[2] - r[0]) * (r[3] - r[1]))
        x0, y0, x1, y1 = rects.pop(0)
        along_x = (x1 - x0) >= (y1 - y0)
        lo, hi = (x0, x1) if along_x else (y0, y1)
        f = rounded(rng.uniform(0.4, 0.6), 2)
        cut = rounded(lo + f * (hi - lo), 1)
        cut = min(max(cut, lo + min_side), hi - min_side)
        if along_x:
            rects += [(x0, y0, cut, y1), (cut, y0, x1, y1)]
            splits.append(Wall((cut, y0), (cut, y1)))
        else:
            rects += [(x0, y0, x1, cut), (x0, cut, x1, y1)]
            splits.append(Wall((x0, cut), (x1, cut)))
    rects.sort(key=lambda r: (r[1], r[0]))
    themes = list(themes)
    order = rng.permutation(len(themes))
    rooms = [Room(themes[int(order[i % len(themes)])], (r[0], r[1]), (r[2], r[3])) for i, r in enumerate(rects)]
    # doorways: away from the junctions where other walls meet this one
    for w in splits:
        L = w.length()
        a = np.array(w.a)
        u = (np.array(w.b) - a) / L
        junctions = [0.0, L]
        for o in splits:
            if o is w:
                continue
            for end in (o.a, o.b):
                d = np.array(end) - a
                along = float(d @ u)
                if abs(float(d[0] * u[1] - d[1] * u[0])) < 1e-6 and 0.0 < along < L:
                    junctions.append(along)
        width = rounded(rng.uniform(MIN_DOORWAY_WIDTH, 1.2), 2)
        margin = width / 2.0 + 0.35
        free = [
            (s0 + margin, s1 - margin)
            for s0, s1 in zip(sorted(junctions)[:-1], sorted(junctions)[1:], strict=True)
            if s1 - s0 > 2.0 * margin
        ]
        if not free:
            raise Retry("no room for a doorway")
        lengths = np.array([s1 - s0 + 1e-6 for s0, s1 in free])
        k = int(rng.choice(len(free), p=lengths / lengths.sum()))
        w.doorways.append((rounded(rng.uniform(*free[k]), 2), width))
    outer = [Wall((0.0, 0.0), (W, 0.0)), Wall((W, 0.0), (W, H)), Wall((W, H), (0.0, H)), Wall((0.0, H), (0.0, 0.0))]
    return rooms, outer + splits
