"""Putting a held object down: palm poses that stand it upright on a spot, and whether it rests in a region.

Plain numpy; the region is a dict as the world file names a place target (``center``, ``size``,
``height`` and optionally ``yaw``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from capermoma_bt.grasping.candidates import GraspCandidate

#: Yaw rotations of the held grasp tried for the put-down (a rotation about the vertical keeps it upright).
PLACE_YAWS = tuple(np.linspace(-math.pi, math.pi, 16, endpoint=False))
#: Height above the surface at which the object is released (m).
RELEASE_CLEARANCE = 0.01
#: Margin (m) beyond the region's half-size within which a seen object still counts as inside: the
#: camera sees the object's near surface, up to its radius from its centre.
SEEN_MARGIN = 0.03


def _rot_z(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def place_poses(
    grasp: GraspCandidate, support: float, region_center: np.ndarray, surface_height: float, yaws=PLACE_YAWS
) -> list[np.ndarray]:
    """Palm poses that put the held object, as grasped, on ``region_center`` (a spot), one per yaw.

    The object's centre is taken at the grasp's closing centre and its bottom at the support height
    it was picked from, so the palm keeps that height above the new surface (plus the release
    clearance) and the grasp's orientation turned about the vertical: the object comes down as it
    stood (upright).
    """
    palm = grasp.pose
    offset = palm[:3, 3] - grasp.center  # palm relative to the object's centre
    above = palm[2, 3] - support  # palm above the object's bottom
    out = []
    for a in yaws:
        R = _rot_z(a)
        T = np.eye(4)
        T[:3, :3] = R @ palm[:3, :3]
        T[:2, 3] = np.asarray(region_center, float)[:2] + (R @ offset)[:2]
        T[2, 3] = surface_height + above + RELEASE_CLEARANCE
        out.append(T)
    return out


def in_region(point: np.ndarray, target: Mapping[str, Any], margin: float = SEEN_MARGIN) -> bool:
    """Whether ``point`` (x, y, z) lies over the region (its yaw respected) and above its surface."""
    center = np.asarray(target["center"], float)[:2]
    yaw = float(target.get("yaw", 0.0))
    c, s = math.cos(yaw), math.sin(yaw)
    d = np.asarray(point, float)[:2] - center
    local = np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1]])
    half = np.asarray(target["size"], float)[:2] / 2.0 + margin
    z = float(point[2])
    return bool(np.all(np.abs(local) <= half)) and float(target["height"]) - 0.01 <= z <= float(target["height"]) + 0.35
