"""A room with one table for the placement tests and the benchmark, and synthetic grasps on it."""

from __future__ import annotations

import numpy as np

from capermoma_bt.grasping.candidates import GraspCandidate

RESOLUTION = 0.05
ORIGIN = (-5.0, -5.0)
TABLE = (0.6, 1.4, -0.3, 0.3)  # x0, x1, y0, y1 of the table's footprint
TABLE_Z = 0.75


def room_grid() -> np.ndarray:
    """(200, 200) occupancy: room walls and the table (not inflated)."""
    n = 200
    centres = ORIGIN[0] + (np.arange(n) + 0.5) * RESOLUTION
    gx, gy = np.meshgrid(centres, centres)
    blocked = (gx < -4.0) | (gx > 4.0) | (gy < -4.0) | (gy > 4.0)
    x0, x1, y0, y1 = TABLE
    blocked |= (gx > x0) & (gx < x1) & (gy > y0) & (gy < y1)
    return blocked


def grasp(position, approach, closing, score=0.8) -> GraspCandidate:
    z = np.asarray(approach, float) / np.linalg.norm(approach)
    y = np.asarray(closing, float)
    y = y - (y @ z) * z
    y /= np.linalg.norm(y)
    pose = np.eye(4)
    pose[:3, :3] = np.column_stack([np.cross(y, z), y, z])
    pose[:3, 3] = np.asarray(position, float) - 0.045 * z  # pad centre at the object
    return GraspCandidate(pose, 0.08, score, z.copy(), 0.9, {"center_depth": 0.045})


def synthetic_grasps(obj_xy=(0.8, 0.1), height=TABLE_Z + 0.04) -> list[GraspCandidate]:
    """Ten grasps of an object on the table: from above and from the side, closing axes around."""
    x, y = obj_xy
    p = (x, y, height)
    out = []
    for k, a in enumerate(np.linspace(0, np.pi, 4, endpoint=False)):
        out.append(grasp(p, (0, 0, -1), (np.cos(a), np.sin(a), 0), 0.9 - 0.01 * k))
    for k, a in enumerate(np.linspace(np.pi / 2, 3 * np.pi / 2, 4)):
        out.append(grasp(p, (np.cos(a + np.pi), np.sin(a + np.pi), 0), (-np.sin(a), np.cos(a), 0), 0.8 - 0.01 * k))
    out.append(grasp(p, (0.5, 0, -0.85), (0, 1, 0), 0.85))
    out.append(grasp(p, (-0.5, 0.3, -0.8), (0.3, 1, 0), 0.84))
    return out
