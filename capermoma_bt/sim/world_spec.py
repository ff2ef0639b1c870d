"""The world spec: what a world file says, as frozen dataclasses (read by :mod:`capermoma_bt.sim.world_file`).

Walls with doorways, tables, objects, the target and its poses, the robot's start, the place
region and what a seed may randomise. Positions on a table are in the table's frame (origin at
the centre of its top, x along its length).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from capermoma_bt.sim.catalog import ObjectKind

#: Free width a doorway needs: the navigation footprint (0.30 m radius + 0.10 m inflation) plus a margin.
MIN_DOORWAY_WIDTH = 0.9
#: A table's colour unless its file says otherwise.
TABLE_RGBA = (0.55, 0.42, 0.28, 1.0)


@dataclass(frozen=True)
class Doorway:
    center: float  # distance along the wall from its start
    width: float
    mark: str = ""


@dataclass(frozen=True)
class WallSpec:
    start: tuple[float, float]
    end: tuple[float, float]
    thickness: float = 0.1
    height: float = 1.2
    doorways: tuple[Doorway, ...] = ()
    mark: str = ""

    def length(self) -> float:
        return math.dist(self.start, self.end)

    def segments(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """The solid pieces (start, end) left between the doorways."""
        a, b = np.array(self.start, float), np.array(self.end, float)
        length = self.length()
        u = (b - a) / length
        cuts = sorted((d.center - d.width / 2.0, d.center + d.width / 2.0) for d in self.doorways)
        pieces, s = [], 0.0
        for lo, hi in cuts:
            if lo > s + 1e-6:
                pieces.append((a + u * s, a + u * lo))
            s = max(s, hi)
        if length > s + 1e-6:
            pieces.append((a + u * s, b))
        return pieces


@dataclass(frozen=True)
class TableSpec:
    name: str
    center: tuple[float, float]
    size: tuple[float, float]
    height: float
    yaw: float = 0.0
    top_thickness: float = 0.04
    legs: bool = False
    friction: float = 0.8
    rgba: tuple[float, float, float, float] = TABLE_RGBA
    mark: str = ""

    def to_world(self, at: Sequence[float]) -> tuple[float, float]:
        """A point in the table's frame (origin at the top's centre) in the world."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return (self.center[0] + c * at[0] - s * at[1], self.center[1] + s * at[0] + c * at[1])

    def corners(self) -> np.ndarray:
        hx, hy = self.size[0] / 2.0, self.size[1] / 2.0
        return np.array([self.to_world(p) for p in ((-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy))])


@dataclass(frozen=True)
class ObjectSpec:
    name: str
    kind: ObjectKind
    role: str  # distractor | decoy | target
    on: str | None
    at: tuple[float, float]  # in the table frame when ``on`` is set, else world x, y
    z: float | None = None  # CoM height when not on a table
    yaw: float = 0.0
    mark: str = ""


@dataclass(frozen=True)
class TargetSpec:
    kind: ObjectKind
    on: str
    poses: tuple[tuple[float, float, float], ...]  # (x, y, yaw) in the table frame
    mark: str = ""
    pose_marks: tuple[str, ...] = ()


@dataclass(frozen=True)
class PlaceTarget:
    on: str
    center: tuple[float, float]  # in the table frame
    size: tuple[float, float]
    mark: str = ""


@dataclass(frozen=True)
class Randomize:
    start_xy: float = 0.0
    start_yaw: float = 0.0
    object_xy: float = 0.0
    object_yaw: float = 0.0
    target_xy: float = 0.0
    target_yaw: float = 0.0
    shuffle_distractors: bool = False


@dataclass(frozen=True)
class RoomSpec:
    name: str
    min: tuple[float, float]
    max: tuple[float, float]


@dataclass(frozen=True)
class WorldSpec:
    """A parsed, validated world file."""

    name: str
    path: str
    description: str
    rooms: tuple[RoomSpec, ...]
    walls: tuple[WallSpec, ...]
    tables: tuple[TableSpec, ...]
    objects: tuple[ObjectSpec, ...]
    target: TargetSpec
    start: tuple[float, float, float]
    start_mark: str
    start_joints: Mapping[str, float]
    place_target: PlaceTarget | None
    randomize: Randomize
    catalog: Mapping[str, ObjectKind]

    def table(self, name: str) -> TableSpec:
        for t in self.tables:
            if t.name == name:
                return t
        raise KeyError(name)

    def bounds(self) -> tuple[float, float, float, float]:
        """(xmin, ymin, xmax, ymax) of the walls."""
        pts = np.array([w.start for w in self.walls] + [w.end for w in self.walls], float)
        return float(pts[:, 0].min()), float(pts[:, 1].min()), float(pts[:, 0].max()), float(pts[:, 1].max())
