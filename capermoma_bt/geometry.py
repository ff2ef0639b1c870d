"""Plane geometry every layer shares: angles.

Plain Python and numpy operators only (no framework, no simulator), so that the algorithm
packages, the skills, the simulator and the experiments can all import it.
"""

from __future__ import annotations

import math
from typing import TypeVar

import numpy as np

Angle = TypeVar("Angle", float, np.ndarray)


def wrap_angle(angle: Angle) -> Angle:
    """``angle`` (radians) wrapped into [-pi, pi).

    Works element-wise on numpy arrays too. The one formula the project uses, so that the same
    angle wraps to the same bits wherever it is wrapped (a trial's trajectory hash depends on it).
    """
    return (angle + math.pi) % (2.0 * math.pi) - math.pi
