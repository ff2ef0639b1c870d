"""Plane geometry every layer shares: angles, oriented rectangles.

Plain Python and numpy operators only (no framework, no simulator), so that the algorithm
packages, the skills, the simulator and the experiments can all import it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TypeVar

import numpy as np

Angle = TypeVar("Angle", float, np.ndarray)


def wrap_angle(angle: Angle) -> Angle:
    """``angle`` (radians) wrapped into [-pi, pi).

    Works element-wise on numpy arrays too. The one formula the project uses, so that the same
    angle wraps to the same bits wherever it is wrapped (a trial's trajectory hash depends on it).

    Two skill helpers still wrap with ``atan2(sin, cos)`` (``capermoma_bt_perception_skills.support.wrap``,
    ``capermoma_bt_core_skills.motion._wrap``): the results differ in the last bit, and the grasp's
    joint targets amplify that into another trajectory (Experiment 1, scenario 1 pose 0: placed
    becomes dropped). They switch to this function together with a rerun of the experiments.
    """
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def rect_corners(center: Sequence[float] | np.ndarray, size: Sequence[float] | np.ndarray, yaw: float) -> np.ndarray:
    """Corners (4, 2) of an oriented rectangle, counter-clockwise."""
    c, s = math.cos(yaw), math.sin(yaw)
    hx, hy = size[0] / 2.0, size[1] / 2.0
    local = np.array([(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)])
    corners: np.ndarray = local @ np.array([[c, s], [-s, c]]) + np.asarray(center, float)
    return corners
