"""The oracle detector: ground-truth segmentation with injected faults.

It reads the simulator's instance segmentation (``frame.segmentation``) and the id-to-label table
(``frame.instance_labels``), so the rest of the pipeline can be tested against a perfect detector
first and then against controlled faults: misses, false positives and box noise.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np

from capermoma_bt.perception.detection import Detection, Detector, box_from_mask
from capermoma_bt.robot.interface import CameraFrame


class OracleDetector(Detector):
    """Detections from ground truth, with configurable faults.

    Parameters (keyword, see :attr:`defaults`):
        miss_rate: Probability that a visible instance is dropped in a frame.
        false_positive_rate: Probability, per wanted label and frame, of one spurious detection
            of that label: on another visible object (half the time, when there is one) or on a
            random background rectangle.
        box_noise_px: Standard deviation of the Gaussian noise added to each box edge (pixels).
        min_pixels: Instances with fewer visible pixels are not reported.
        score_scale_pixels: Score = ``1 - exp(-pixels / score_scale_pixels)``: a small, far or
            occluded object gets a low score, as a learned detector would give it.
        false_positive_score: ``(low, high)`` uniform range of a false positive's score.
    """

    name: ClassVar[str] = "oracle"
    defaults: ClassVar[Mapping[str, Any]] = {
        "miss_rate": 0.0,
        "false_positive_rate": 0.0,
        "box_noise_px": 0.0,
        "min_pixels": 20,
        "score_scale_pixels": 150.0,
        "false_positive_score": (0.3, 0.9),
    }

    def detect(self, frame: CameraFrame) -> list[Detection]:
        p = self.params
        seg = frame.segmentation
        h, w = seg.shape
        out: list[Detection] = []
        # Each rng draw below happens in a fixed order, so a seed fixes the faults exactly.
        for inst_id, label in sorted(frame.instance_labels.items()):
            if not self.wants(label):
                continue
            mask = seg == inst_id
            n = int(np.count_nonzero(mask))
            if n < p["min_pixels"]:
                continue
            if self.rng.random() < p["miss_rate"]:
                continue
            tight = box_from_mask(mask)
            if tight is None:  # an empty mask (min_pixels 0, an instance out of view): nothing to box
                continue
            box = self._noisy_box(tight, w, h)
            score = float(1.0 - np.exp(-n / p["score_scale_pixels"]))
            out.append(Detection(label, score, box, mask))
        if p["false_positive_rate"] > 0.0:
            for label in self._false_positive_labels(frame):
                if self.rng.random() < p["false_positive_rate"]:
                    fp = self._false_positive(frame, label)
                    if fp is not None:
                        out.append(fp)
        out.sort(key=lambda d: -d.score)
        return out

    def _noisy_box(self, box: tuple[int, int, int, int], w: int, h: int) -> tuple[int, int, int, int]:
        sigma = self.params["box_noise_px"]
        if sigma <= 0.0:
            return box
        u0, v0, u1, v1 = (np.asarray(box, float) + self.rng.normal(0.0, sigma, 4)).round().astype(int)
        u0, u1 = int(np.clip(u0, 0, w - 1)), int(np.clip(u1, 1, w))
        v0, v1 = int(np.clip(v0, 0, h - 1)), int(np.clip(v1, 1, h))
        return (u0, v0, max(u1, u0 + 1), max(v1, v0 + 1))

    def _false_positive_labels(self, frame: CameraFrame) -> tuple[str, ...]:
        if self.labels is not None:
            return self.labels
        return tuple(sorted(set(frame.instance_labels.values())))

    def _false_positive(self, frame: CameraFrame, label: str) -> Detection | None:
        seg = frame.segmentation
        h, w = seg.shape
        others = [i for i, lab in sorted(frame.instance_labels.items()) if lab != label]
        use_object = bool(others) and self.rng.random() < 0.5
        mask = None
        if use_object:
            mask = seg == others[int(self.rng.integers(len(others)))]
            if np.count_nonzero(mask) < self.params["min_pixels"]:
                mask = None
        if mask is None:
            # A background rectangle of 5-20 % of the image's size, anywhere.
            bw = int(self.rng.integers(max(2, w // 20), max(3, w // 5)))
            bh = int(self.rng.integers(max(2, h // 20), max(3, h // 5)))
            u0 = int(self.rng.integers(0, w - bw + 1))
            v0 = int(self.rng.integers(0, h - bh + 1))
            mask = np.zeros((h, w), bool)
            mask[v0 : v0 + bh, u0 : u0 + bw] = True
        lo, hi = self.params["false_positive_score"]
        score = float(self.rng.uniform(lo, hi))
        box = box_from_mask(mask)
        if box is None:  # an empty object mask (min_pixels 0): no false positive
            return None
        return Detection(label, score, box, mask)
