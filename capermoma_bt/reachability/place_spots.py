"""Where in a place region to put an object down: candidate spots, free of what stands there.

A place region (centre, size, yaw, surface height) may lie anywhere on a support: in the middle of a
large table, at its far edge, in a corner against a wall. Trying only its centre fails when the
centre is out of the arm's reach or taken by another object, although most of the region is fine.
:func:`region_spots` spreads candidate spots over the region (a grid, the centre first, then by
distance from it), keeping the object's footprint inside; :func:`free_spots` drops those where the
camera sees something standing on the surface within the footprint. The placement then asks the
inverse reachability map for base poses for every spot at once (``place_base``) and the best pair
wins, so the spot the arm reaches best from a free base pose is chosen.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from capermoma_bt.mapping.costfield import distance_field

#: Spacing of the candidate spots (m).
SPOT_STEP = 0.05
#: Most spots handed on (the nearest to the centre first): keeps the placement search small.
MAX_SPOTS = 25
#: Height above the surface from which a seen point counts as something standing there (m).
OBSTACLE_HEIGHT = 0.015


def region_spots(
    center: Sequence[float],
    size: Sequence[float],
    yaw: float,
    *,
    margin: float = 0.0,
    step: float = SPOT_STEP,
    max_spots: int = MAX_SPOTS,
) -> np.ndarray:
    """Candidate object centres ``(N, 2)`` in the region, the centre first, then by distance from it.

    Args:
        center: The region's centre (map x, y).
        size: Its extent along its own x and y (m).
        yaw: Its orientation (rad).
        margin: Kept between a spot and the region's border (e.g. a fraction of the object's radius);
            a region smaller than twice the margin gives its centre only.
        step: Grid spacing (m); coarser where the region would need more than ``max_spots``.
        max_spots: At most this many spots (the nearest to the centre).
    """
    hx = max(0.0, float(size[0]) / 2.0 - margin)
    hy = max(0.0, float(size[1]) / 2.0 - margin)
    # a large region gets a coarser grid, so that the spots still cover all of it
    step = max(float(step), math.sqrt(4.0 * hx * hy / max(max_spots, 1)))
    nx, ny = int(math.floor(hx / step + 1e-9)), int(math.floor(hy / step + 1e-9))
    gx, gy = np.meshgrid(np.arange(-nx, nx + 1) * step, np.arange(-ny, ny + 1) * step)
    local = np.column_stack([gx.ravel(), gy.ravel()])
    order = np.lexsort((local[:, 1], local[:, 0], np.hypot(local[:, 0], local[:, 1])))
    local = local[order][:max_spots]
    c, s = math.cos(yaw), math.sin(yaw)
    rot = np.array([[c, -s], [s, c]])
    return local @ rot.T + np.asarray(center, float)[:2]


def free_spots(
    spots: np.ndarray,
    points: np.ndarray | None,
    surface_height: float,
    radius: float,
    *,
    obstacle_height: float = OBSTACLE_HEIGHT,
    max_height: float = 0.5,
) -> np.ndarray:
    """Which spots ``(N,)`` have nothing seen standing within ``radius`` of them.

    Args:
        spots: Candidate object centres ``(N, 2)`` (map frame).
        points: Points the camera saw ``(M, 3)`` (map frame), or ``None`` (then every spot is free).
        surface_height: Height of the region's surface (m).
        radius: The object's footprint radius (plus a margin) around each spot.
        obstacle_height: Points at least this far above the surface are obstacles (the surface's own
            points, with the depth noise, lie below it).
        max_height: Points higher than this above the surface are ignored (the robot's own arm, shelves).
    """
    spots = np.asarray(spots, float).reshape(-1, 2)
    if points is None or len(points) == 0:
        return np.ones(len(spots), bool)
    pts = np.asarray(points, float).reshape(-1, 3)
    rel = pts[:, 2] - float(surface_height)
    above = pts[(rel >= obstacle_height) & (rel <= max_height), :2]
    if len(above) == 0:
        return np.ones(len(spots), bool)
    d2 = ((spots[:, None, :] - above[None, :, :]) ** 2).sum(-1)
    return ~(d2 <= radius * radius).any(axis=1)


def stop_near(
    center: Sequence[float],
    robot_xy: Sequence[float],
    passable: np.ndarray,
    resolution: float,
    origin_xy: Sequence[float],
    *,
    distance: float,
    directions: int = 16,
) -> np.ndarray | None:
    """Where to stop ``distance`` from a place region before planning the base: ``(x, y, heading)`` or None.

    The first stop used to lie on the straight line from the region to the robot, which ends in a
    wall or a cabinet when the region's support stands against a wall or in a corner. Here
    ``directions`` points on the circle of ``distance`` around ``center`` are tried, and the one the
    robot reaches by the shortest path through ``passable`` cells wins (row = y, col = x, cells of
    ``resolution`` from ``origin_xy``); it faces the centre. ``None`` when no point is reachable.
    """
    c = np.asarray(center, float)[:2]
    r = np.asarray(robot_xy, float)[:2]
    toward = math.atan2(r[1] - c[1], r[0] - c[0])
    angles = toward + 2.0 * math.pi * np.arange(directions) / directions
    pts = c[None, :] + distance * np.column_stack([np.cos(angles), np.sin(angles)])
    cells = np.floor((np.vstack([pts, r[None]]) - np.asarray(origin_xy, float)[:2]) / resolution).astype(int)[:, ::-1]
    field = distance_field(passable, cells[-1], resolution, start_search_m=0.8)
    h, w = passable.shape
    best, best_cost = None, math.inf
    for k, (row, col) in enumerate(cells[:-1]):
        if 0 <= row < h and 0 <= col < w and passable[row, col] and field[row, col] < best_cost:
            best, best_cost = k, float(field[row, col])
    if best is None:
        return None
    heading = math.atan2(c[1] - pts[best, 1], c[0] - pts[best, 0])
    return np.array([pts[best, 0], pts[best, 1], heading])


def nearest_in_region(point: Sequence[float], center: Sequence[float], size: Sequence[float], yaw: float) -> np.ndarray:
    """The point of the region (a rectangle) nearest ``point``: where to head for from afar."""
    c, s = math.cos(yaw), math.sin(yaw)
    d = np.asarray(point, float)[:2] - np.asarray(center, float)[:2]
    local = np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1]])
    half = np.asarray(size, float)[:2] / 2.0
    local = np.clip(local, -half, half)
    return np.asarray(center, float)[:2] + np.array([c * local[0] - s * local[1], s * local[0] + c * local[1]])
