"""The HSR's parallel hand as a few boxes, in the palm frame our robot uses.

Palm frame (``hand_palm_link``): origin at the palm's front face, ``+z`` is the approach
direction (out of the palm, toward the object), ``y`` is the closing direction (the two
fingers close along ``+y``/``-y``), ``x = y x z`` completes it. The real fingertips sit
0.046-0.094 m in front of the palm along ``+z`` depending on the opening; we model the
fingers as boxes from the palm to ``fingertip_reach`` and the pads (the part that holds the
object) as the last ``finger_depth`` of them: the *closing region*.

All volumes are axis-aligned boxes in the palm frame, so a point test is six comparisons:
that is what keeps the hand search vectorised.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class HandGeometry:
    """Dimensions of the HSR hand (metres).

    Attributes:
        max_opening: Largest fingertip separation (thesis: 135 mm).
        finger_depth: Length of the finger pads along the approach: the closing region's depth.
        finger_width: Extent of a finger along the palm's x axis: the closing region's height.
        finger_thickness: Extent of a finger along the closing axis (y).
        palm_depth: Thickness of the palm box behind the palm's front face (z in [-palm_depth, 0]).
        palm_width: Extent of the palm along x.
        fingertip_reach: Distance of the fingertips in front of the palm (between the real
            0.046 and 0.094 m).
        wrist_radius: Half-size of the square box that stands for the wrist behind the palm.
        wrist_length: Length of that wrist box along -z behind the palm.
        min_width: The hand cannot hold anything thinner than this (fingers touch).
        width_margin: Clearance added to the measured object width on each side.
    """

    max_opening: float = 0.135
    finger_depth: float = 0.05
    finger_width: float = 0.02
    finger_thickness: float = 0.012
    palm_depth: float = 0.03
    palm_width: float = 0.07
    fingertip_reach: float = 0.07
    wrist_radius: float = 0.035
    wrist_length: float = 0.10
    min_width: float = 0.005
    width_margin: float = 0.005

    def __post_init__(self) -> None:
        if not 0.0 < self.finger_depth <= self.fingertip_reach:
            raise ValueError("HandGeometry: need 0 < finger_depth <= fingertip_reach")
        if self.max_opening <= self.min_width:
            raise ValueError("HandGeometry: max_opening must exceed min_width")

    # --- the closing region -------------------------------------------------------------
    @property
    def closing_z(self) -> tuple[float, float]:
        """(near, far) limits of the closing region along the approach (palm frame z)."""
        return self.fingertip_reach - self.finger_depth, self.fingertip_reach

    @property
    def closing_center_z(self) -> float:
        """Depth of the closing region's centre in front of the palm."""
        near, far = self.closing_z
        return 0.5 * (near + far)

    def collision_boxes(self, opening: float | None = None, center_y: float = 0.0) -> np.ndarray:
        """The hand's solid volumes as boxes ``(K, 2, 3)`` of (min corner, max corner), palm frame.

        Args:
            opening: Inner fingertip separation (default: ``max_opening``, the pre-grasp).
            center_y: Shift of the fingers along the closing axis (the hand is centred on the
                object by moving it sideways).

        Returns:
            Left finger, right finger, palm, wrist.
        """
        w = self.max_opening if opening is None else opening
        half_x = 0.5 * self.finger_width
        t = self.finger_thickness
        reach = self.fingertip_reach
        outer = 0.5 * w + t
        boxes = [
            [[-half_x, center_y + 0.5 * w, 0.0], [half_x, center_y + outer, reach]],  # left finger (+y)
            [[-half_x, center_y - outer, 0.0], [half_x, center_y - 0.5 * w, reach]],  # right finger (-y)
            [
                [-0.5 * self.palm_width, center_y - outer, -self.palm_depth],
                [0.5 * self.palm_width, center_y + outer, 0.0],
            ],  # palm
            [
                [-self.wrist_radius, center_y - self.wrist_radius, -self.palm_depth - self.wrist_length],
                [self.wrist_radius, center_y + self.wrist_radius, -self.palm_depth],
            ],  # wrist
        ]
        return np.asarray(boxes, dtype=float)

    def closing_box(self, opening: float | None = None, center_y: float = 0.0) -> np.ndarray:
        """The closing region as one box ``(2, 3)`` in the palm frame."""
        w = self.max_opening if opening is None else opening
        near, far = self.closing_z
        half_x = 0.5 * self.finger_width
        return np.array([[-half_x, center_y - 0.5 * w, near], [half_x, center_y + 0.5 * w, far]])

    def box_corners_world(self, pose: np.ndarray, opening: float | None = None) -> np.ndarray:
        """Corners ``(K*8, 3)`` of the solid volumes at a palm pose (4x4, map frame)."""
        boxes = self.collision_boxes(opening)
        corners = []
        for lo, hi in boxes:
            for ix in (0, 1):
                for iy in (0, 1):
                    for iz in (0, 1):
                        corners.append([(lo, hi)[ix][0], (lo, hi)[iy][1], (lo, hi)[iz][2]])
        c = np.asarray(corners)
        return c @ pose[:3, :3].T + pose[:3, 3]


#: The HSR hand with the default dimensions.
HSR_HAND = HandGeometry()
