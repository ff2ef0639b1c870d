"""A generated world's furniture: kinds and room themes, placing pieces, and the connectivity grid.

Part of the world generator (:mod:`capermoma_bt.sim.worldgen`). Pieces stand against a wall, in
a corner, turned in a corner, or free; they keep :data:`FURNITURE_GAP` between them and doorways
clear. :class:`ReachGrid` tells which base positions the robot's centre can reach from the start.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from capermoma_bt.geometry import rect_corners
from capermoma_bt.lazy_modules import lazy_module
from capermoma_bt.robot import hsrb_model as hm
from capermoma_bt.sim.floorplan import Retry, Room, Wall, convex_overlap, poly_distance, rounded

ndimage = lazy_module("scipy.ndimage")

#: Free space kept between two pieces of furniture (the robot's 0.6 m body plus margins).
FURNITURE_GAP = 0.9
#: Distance from the furniture edge at which the base stands to reach onto it.
APPROACH_OFFSET = 0.45
#: Grid of the connectivity check, and the radius by which walls and furniture are grown in it.
GRID = 0.05
NAV_RADIUS = hm.NAV_ROBOT_RADIUS + 0.03


@dataclass(frozen=True)
class Furniture:
    """A kind of furniture: size ranges (length along its x, depth), height range, how it stands."""

    size: tuple[tuple[float, float], tuple[float, float]]
    height: tuple[float, float]
    support: bool  # objects may stand on it (the target, distractors, the place region)
    modes: tuple[str, ...]  # wall | corner | corner_turned | free | free_turned
    rgba: tuple[float, float, float, float] = (0.55, 0.42, 0.28, 1.0)


FURNITURE: dict[str, Furniture] = {
    "coffee_table": Furniture(
        ((0.8, 1.2), (0.45, 0.65)), (0.35, 0.45), True, ("free", "free_turned", "wall"), (0.45, 0.32, 0.22, 1.0)
    ),
    "side_table": Furniture(
        ((0.4, 0.6), (0.4, 0.55)), (0.45, 0.62), True, ("corner", "corner_turned", "wall", "free_turned")
    ),
    "nightstand": Furniture(((0.4, 0.5), (0.35, 0.45)), (0.5, 0.62), True, ("wall", "corner")),
    "dining_table": Furniture(((1.1, 1.6), (0.75, 0.9)), (0.72, 0.76), True, ("free", "free_turned", "wall")),
    "desk": Furniture(((1.0, 1.4), (0.55, 0.7)), (0.72, 0.76), True, ("wall", "corner")),
    "counter": Furniture(((1.0, 1.8), (0.55, 0.62)), (0.86, 0.92), True, ("wall", "corner"), (0.78, 0.76, 0.72, 1.0)),
    "low_shelf": Furniture(((0.8, 1.2), (0.3, 0.4)), (0.75, 0.85), True, ("wall", "corner"), (0.60, 0.48, 0.35, 1.0)),
    "cabinet": Furniture(((0.5, 1.0), (0.4, 0.5)), (1.0, 1.4), False, ("wall", "corner"), (0.50, 0.40, 0.30, 1.0)),
    "sofa": Furniture(((1.6, 2.0), (0.8, 0.9)), (0.8, 0.85), False, ("wall",), (0.35, 0.38, 0.50, 1.0)),
    "chair": Furniture(
        ((0.42, 0.48), (0.42, 0.48)), (0.85, 0.95), False, ("free", "free_turned"), (0.40, 0.30, 0.20, 1.0)
    ),
    "plant": Furniture(((0.35, 0.45), (0.35, 0.45)), (0.8, 1.2), False, ("corner", "free"), (0.25, 0.45, 0.20, 1.0)),
    "moving_box": Furniture(
        ((0.4, 0.6), (0.3, 0.45)), (0.3, 0.5), False, ("free", "free_turned", "wall"), (0.70, 0.55, 0.35, 1.0)
    ),
}

#: Room themes: a name and the furniture they draw from (supports first: every room has one).
THEMES: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "living room": (("coffee_table", "side_table", "low_shelf"), ("sofa", "plant", "chair")),
    "kitchen": (("counter", "dining_table", "side_table"), ("chair", "cabinet", "moving_box")),
    "office": (("desk", "side_table", "low_shelf"), ("chair", "cabinet", "plant")),
    "bedroom": (("nightstand", "desk", "side_table"), ("cabinet", "plant", "moving_box")),
    "hall": (("side_table", "low_shelf", "coffee_table"), ("plant", "moving_box", "chair")),
}


@dataclass
class Piece:
    name: str
    kind: str
    center: tuple[float, float]
    size: tuple[float, float]
    height: float
    yaw: float
    mode: str
    room: int
    rgba: tuple[float, float, float, float]

    @property
    def support(self) -> bool:
        return FURNITURE[self.kind].support

    def corners(self) -> np.ndarray:
        return rect_corners(self.center, self.size, self.yaw)

    def to_world(self, at: Sequence[float]) -> np.ndarray:
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return np.array([self.center[0] + c * at[0] - s * at[1], self.center[1] + s * at[0] + c * at[1]])

    def edges(self) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """Each side as (start, end, outward unit normal)."""
        cs = self.corners()
        out = []
        centre = np.asarray(self.center)
        for i in range(4):
            a, b = cs[i], cs[(i + 1) % 4]
            d = b - a
            n = np.array([d[1], -d[0]]) / np.linalg.norm(d)
            if n @ ((a + b) / 2.0 - centre) < 0:
                n = -n
            out.append((a, b, n))
        return out


def _pose_for(
    rng: np.random.Generator, room: Room, size: tuple[float, float], mode: str
) -> tuple[tuple[float, float], float]:
    """A centre and yaw for a piece of ``size`` in ``room`` standing as ``mode`` says."""
    x0, y0, x1, y1 = room.interior()
    gap = rounded(rng.uniform(0.01, 0.04))
    length, depth = size
    if mode == "wall":
        side = int(rng.integers(4))  # 0 south, 1 east, 2 north, 3 west: the piece's back to that wall
        yaw = (0.0, math.pi / 2.0, math.pi, -math.pi / 2.0)[side]
        if side in (0, 2):
            lo, hi = x0 + length / 2.0 + 0.05, x1 - length / 2.0 - 0.05
            if hi <= lo:
                raise Retry("too long for the wall")
            cx = rng.uniform(lo, hi)
            cy = y0 + gap + depth / 2.0 if side == 0 else y1 - gap - depth / 2.0
        else:
            lo, hi = y0 + length / 2.0 + 0.05, y1 - length / 2.0 - 0.05
            if hi <= lo:
                raise Retry("too long for the wall")
            cy = rng.uniform(lo, hi)
            cx = x1 - gap - depth / 2.0 if side == 1 else x0 + gap + depth / 2.0
        return (cx, cy), yaw
    if mode in ("corner", "corner_turned"):
        corner = int(rng.integers(4))
        sx, sy = (1, 1, -1, -1)[corner], (1, -1, -1, 1)[corner]  # inward directions
        px, py = (x0, x0, x1, x1)[corner], (y0, y1, y1, y0)[corner]
        if mode == "corner":
            yaw = float(rng.choice([0.0, math.pi / 2.0]))
        else:
            yaw = float(rng.choice([-1.0, 1.0]) * rng.uniform(0.3, 0.7))
        hx = abs(math.cos(yaw)) * length / 2.0 + abs(math.sin(yaw)) * depth / 2.0
        hy = abs(math.sin(yaw)) * length / 2.0 + abs(math.cos(yaw)) * depth / 2.0
        return (px + sx * (gap + hx), py + sy * (gap + hy)), yaw
    # free: at least FURNITURE_GAP from the walls, so the robot walks all the way around
    yaw = float(rng.choice([0.0, math.pi / 2.0])) if mode == "free" else float(rng.uniform(-math.pi, math.pi))
    hx = abs(math.cos(yaw)) * length / 2.0 + abs(math.sin(yaw)) * depth / 2.0
    hy = abs(math.sin(yaw)) * length / 2.0 + abs(math.cos(yaw)) * depth / 2.0
    m = FURNITURE_GAP
    if x1 - x0 <= 2 * (hx + m) + 1e-9 or y1 - y0 <= 2 * (hy + m) + 1e-9:  # (equal: rounding may cross)
        raise Retry("room too small to stand free")
    return (rng.uniform(x0 + m + hx, x1 - m - hx), rng.uniform(y0 + m + hy, y1 - m - hy)), yaw


def _fits(piece_corners: np.ndarray, room: Room, placed: list[Piece], zones: list[np.ndarray]) -> bool:
    x0, y0, x1, y1 = room.interior()
    if (
        piece_corners[:, 0].min() < x0 + 0.005
        or piece_corners[:, 0].max() > x1 - 0.005
        or piece_corners[:, 1].min() < y0 + 0.005
        or piece_corners[:, 1].max() > y1 - 0.005
    ):
        return False
    if any(poly_distance(piece_corners, p.corners()) < FURNITURE_GAP for p in placed):
        return False
    return not any(convex_overlap(piece_corners, z) for z in zones)


def furnish(rng: np.random.Generator, rooms: list[Room], walls: list[Wall], clutter: str) -> list[Piece]:
    zones = [z for w in walls for z in w.door_zones()]
    placed: list[Piece] = []
    counts: dict[str, int] = {}

    def add(kind: str, room_index: int, tries: int = 25) -> Piece | None:
        f = FURNITURE[kind]
        room = rooms[room_index]
        for _ in range(tries):
            size = (rounded(rng.uniform(*f.size[0]), 2), rounded(rng.uniform(*f.size[1]), 2))
            mode = str(rng.choice(f.modes))
            try:
                centre, yaw = _pose_for(rng, room, size, mode)
            except Retry:
                continue
            centre, yaw = (rounded(centre[0]), rounded(centre[1])), rounded(yaw)
            corners = rect_corners(centre, size, yaw)
            if not _fits(corners, room, placed, zones):
                continue
            counts[kind] = counts.get(kind, 0) + 1
            piece = Piece(
                f"{kind}_{counts[kind]}",
                kind,
                centre,
                size,
                rounded(rng.uniform(*f.height), 2),
                yaw,
                mode,
                room_index,
                f.rgba,
            )
            placed.append(piece)
            return piece
        return None

    for i, room in enumerate(rooms):
        supports, obstacles = THEMES[room.name]
        n_support = int(rng.integers(1, 3)) + (1 if clutter == "high" else 0)
        picks = [supports[int(k)] for k in rng.permutation(len(supports))][:n_support]
        for kind in picks:
            add(kind, i)
        n_obst = int(rng.integers(0, 2)) + (1 if clutter == "high" else 0)
        for _ in range(n_obst):
            add(obstacles[int(rng.integers(len(obstacles)))], i)
    return placed


class ReachGrid:
    """Walls and furniture on a 5 cm grid; what a robot's centre can reach from a point."""

    def __init__(self, width: float, height: float, walls: list[Wall], pieces: list[Piece]) -> None:
        self.x0, self.y0 = -0.2, -0.2
        self.nx = int(math.ceil((width + 0.4) / GRID))
        self.ny = int(math.ceil((height + 0.4) / GRID))
        xs = self.x0 + (np.arange(self.nx) + 0.5) * GRID
        ys = self.y0 + (np.arange(self.ny) + 0.5) * GRID
        self.px, self.py = np.meshgrid(xs, ys)  # (ny, nx)
        occ = np.zeros((self.ny, self.nx), bool)
        for w in walls:
            for box in w.solid_boxes():
                occ |= self._inside(box)
        for p in pieces:
            occ |= self._inside(p.corners())
        outside = (self.px < 0.0) | (self.py < 0.0) | (self.px > width) | (self.py > height)
        self.clearance = ndimage.distance_transform_edt(~(occ | outside)) * GRID
        self.free = self.clearance > NAV_RADIUS
        self.reach: np.ndarray | None = None

    def _inside(self, poly: np.ndarray) -> np.ndarray:
        inside = np.ones(self.px.shape, bool)
        for i in range(len(poly)):
            a, b = poly[i], poly[(i + 1) % len(poly)]
            inside &= ((b[0] - a[0]) * (self.py - a[1]) - (b[1] - a[1]) * (self.px - a[0])) >= 0.0
        return inside

    def cell(self, p: Sequence[float]) -> tuple[int, int] | None:
        c, r = int((p[0] - self.x0) / GRID), int((p[1] - self.y0) / GRID)
        return (r, c) if 0 <= r < self.ny and 0 <= c < self.nx else None

    def connect_from(self, p: Sequence[float]) -> bool:
        cell = self.cell(p)
        if cell is None or not self.free[cell]:
            return False
        labels, _ = ndimage.label(self.free)
        self.reach = labels == labels[cell]
        return True

    def reachable(self, p: Sequence[float]) -> bool:
        cell = self.cell(p)
        return cell is not None and self.reach is not None and bool(self.reach[cell])


def base_spots(piece: Piece, grid: ReachGrid) -> list[np.ndarray]:
    """Free, reachable base positions APPROACH_OFFSET off each side of ``piece`` (every 10 cm)."""
    spots = []
    for a, b, n in piece.edges():
        L = float(np.linalg.norm(b - a))
        for t in np.arange(0.05, L - 0.05 + 1e-9, 0.1):
            q = a + (b - a) * (t / L) + n * APPROACH_OFFSET
            if grid.reachable(q):
                spots.append(q)
    return spots
