"""A colour and shape detector with OpenCV: no ground truth used.

Per label, a table gives HSV ranges (OpenCV's scale: H in [0, 180), S and V in [0, 256)) and shape
checks. A frame is converted to HSV once; for each wanted label the in-range pixels are cleaned by a
morphological closing (specular highlights, thin occluders) and opening (speckle), and each outer
contour becomes a candidate whose filled contour is its mask. A candidate is kept when its area,
solidity (area / convex hull area), circularity (4 pi A / P^2), circle fill (pixel count / area of
the minimum enclosing circle, radius + half a pixel) and aspect ratio (long / short side of the minimum-area rectangle) are
within the label's limits. Circle fill tells a round blob from a square one even when both are a
few pixels wide: a disc fills 0.85-0.98 of its enclosing circle at radii of 5-40 px, a square
about 2/pi = 0.64, while pixelation pulls a small disc's circularity (0.76 at 5 px) below a square's
(pi/4 = 0.785).

Score: ``(1 - exp(-area / score_scale_px)) * (0.6 + 0.4 * quality)``, where ``quality`` is the mean
of the candidate's solidity and circularity: large, clean blobs score high.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np

from capermoma_bt.errors import UserError
from capermoma_bt.lazy_modules import lazy_module
from capermoma_bt.perception.detection import Detection, Detector
from capermoma_bt.robot.interface import CameraFrame

cv2 = lazy_module("cv2")

#: Default colour table: the simulator's objects are coloured (apple rgba about (0.85, 0.1, 0.1),
#: a yellow mustard bottle, a dark blue mug). ``hsv``: list of (low, high) HSV triples (red wraps
#: around H = 0, so it has two ranges). Shape limits: ``min_area_px``, ``max_area_frac`` (of the
#: image), ``solidity_min``, ``circularity_min``, ``circle_fill_min``, ``aspect_min``/``aspect_max``.
#: The apple's circle fill limit, 0.77, was set from the simulator's scenario 4: over views at 1-2.5 m
#: from six directions the apple fills 0.79-0.89 of its enclosing circle (0.68-0.72 in two partial views), the red decoy
#: cube 0.63-0.75 (scripts/measure_color_shapes.py).
DEFAULT_COLOR_TABLE: dict[str, dict[str, Any]] = {
    "apple": {
        "hsv": [((0, 110, 40), (9, 255, 255)), ((170, 110, 40), (179, 255, 255))],
        "min_area_px": 30,
        "max_area_frac": 0.5,
        "solidity_min": 0.85,
        "circularity_min": 0.55,
        "circle_fill_min": 0.77,
        "aspect_min": 1.0,
        "aspect_max": 1.6,
    },
    "mustard_bottle": {
        "hsv": [((18, 110, 60), (38, 255, 255))],
        "min_area_px": 30,
        "max_area_frac": 0.5,
        "solidity_min": 0.75,
        "circularity_min": 0.0,
        "circle_fill_min": 0.0,
        "aspect_min": 1.2,
        "aspect_max": 4.5,
    },
    "coffee_cup": {
        "hsv": [((100, 90, 25), (130, 255, 255))],
        "min_area_px": 30,
        "max_area_frac": 0.5,
        "solidity_min": 0.7,
        "circularity_min": 0.0,
        "circle_fill_min": 0.0,
        "aspect_min": 1.0,
        "aspect_max": 2.5,
    },
}

_SHAPE_KEYS = (
    "min_area_px",
    "max_area_frac",
    "solidity_min",
    "circularity_min",
    "circle_fill_min",
    "aspect_min",
    "aspect_max",
)


class ColorDetector(Detector):
    """HSV thresholds plus shape checks, connected components to masks.

    Parameters (keyword, see :attr:`defaults`):
        color_table: Per-label overrides merged into :data:`DEFAULT_COLOR_TABLE` (a new label
            needs ``hsv`` and may give any shape limit).
        open_px: Side of the square kernel of the opening (speckle removal); 0 disables it.
        close_px: Side of the square kernel of the closing (fills highlights); 0 disables it.
        score_scale_px: Area at which the size term of the score reaches ``1 - 1/e``.
    """

    name: ClassVar[str] = "color"
    defaults: ClassVar[Mapping[str, Any]] = {
        "color_table": {},
        "open_px": 3,
        "close_px": 5,
        "score_scale_px": 150.0,
    }

    def __init__(self, labels=None, rng=None, **params: Any) -> None:
        super().__init__(labels, rng, **params)
        table = copy.deepcopy(DEFAULT_COLOR_TABLE)
        for label, entry in dict(self.params["color_table"]).items():
            merged = {**table.get(label, {}), **entry}
            if "hsv" not in merged:
                raise UserError(
                    f"color detector: label '{label}' has no 'hsv' ranges; give [[[h, s, v], [h, s, v]], ...]"
                )
            for key in _SHAPE_KEYS:
                merged.setdefault(key, DEFAULT_COLOR_TABLE["coffee_cup"][key])
            table[label] = merged
        if self.labels is not None:
            missing = [lab for lab in self.labels if lab not in table]
            if missing:
                raise UserError(
                    f"color detector: no colour entry for {', '.join(missing)}; add it with the 'color_table' parameter"
                )
        self.table = table
        k_open, k_close = int(self.params["open_px"]), int(self.params["close_px"])
        self._open = np.ones((k_open, k_open), np.uint8) if k_open > 1 else None
        self._close = np.ones((k_close, k_close), np.uint8) if k_close > 1 else None

    def label_mask(self, hsv: np.ndarray, label: str) -> np.ndarray:
        """The cleaned uint8 (0/255) in-range mask of ``label`` in an HSV image."""
        entry = self.table[label]
        mask = None
        for lo, hi in entry["hsv"]:
            m = cv2.inRange(hsv, np.asarray(lo, np.uint8), np.asarray(hi, np.uint8))
            mask = m if mask is None else cv2.bitwise_or(mask, m)
        if mask is None:  # an empty list of ranges: no pixel is in range
            mask = np.zeros(hsv.shape[:2], np.uint8)
        # Close first: an opening would widen a highlight's notch in a small blob beyond repair.
        if self._close is not None:
            mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, self._close)
        if self._open is not None:
            mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, self._open)
        return mask

    def detect(self, frame: CameraFrame) -> list[Detection]:
        rgb = np.ascontiguousarray(frame.rgb[..., :3])
        hsv = cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV)
        h, w = hsv.shape[:2]
        out: list[Detection] = []
        labels = self.labels if self.labels is not None else tuple(self.table)
        for label in labels:
            entry = self.table[label]
            binary = self.label_mask(hsv, label)
            contours, _ = cv2.findContours(binary, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
            for contour in contours:
                det = self._candidate(contour, label, entry, h, w)
                if det is not None:
                    out.append(det)
        out.sort(key=lambda d: -d.score)
        return out

    def _candidate(self, contour: np.ndarray, label: str, entry: Mapping[str, Any], h: int, w: int) -> Detection | None:
        x, y, bw, bh = cv2.boundingRect(contour)
        roi = np.zeros((bh, bw), np.uint8)
        cv2.drawContours(roi, [contour - np.array([x, y])], -1, 1, thickness=cv2.FILLED)
        # Pixel count, not the contour polygon's area: the polygon runs through the boundary
        # pixels' centres and misses half of them, which matters for a 10-pixel apple.
        pixels = float(np.count_nonzero(roi))
        if pixels < entry["min_area_px"] or pixels > entry["max_area_frac"] * h * w:
            return None
        area = float(cv2.contourArea(contour))
        hull_area = float(cv2.contourArea(cv2.convexHull(contour)))
        solidity = area / hull_area if hull_area > 0 else 0.0
        perimeter = float(cv2.arcLength(contour, True))
        circularity = min(1.0, 4.0 * np.pi * area / (perimeter * perimeter)) if perimeter > 0 else 0.0
        (_, _), (rw, rh), _ = cv2.minAreaRect(contour)
        aspect = (max(rw, rh) + 1.0) / (min(rw, rh) + 1.0)  # pixel extents, not centre distances
        (_, _), radius = cv2.minEnclosingCircle(contour)
        circle_fill = min(1.0, pixels / (np.pi * (radius + 0.5) ** 2))
        if (
            solidity < entry["solidity_min"]
            or circularity < entry["circularity_min"]
            or circle_fill < entry["circle_fill_min"]
            or not entry["aspect_min"] <= aspect <= entry["aspect_max"]
        ):
            return None
        mask = np.zeros((h, w), bool)
        mask[y : y + bh, x : x + bw] = roi.astype(bool)
        quality = 0.5 * (solidity + circularity)
        score = (1.0 - np.exp(-pixels / self.params["score_scale_px"])) * (0.6 + 0.4 * quality)
        return Detection(label, float(score), (x, y, x + bw, y + bh), mask)
