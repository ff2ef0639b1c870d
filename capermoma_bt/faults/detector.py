"""Faults at the detector's output: missed objects and false detections, for every detector plugin.

:class:`FaultyDetector` wraps whatever :class:`~capermoma_bt.perception.detection.Detector` the
trial uses (oracle, colour, learned, a third party's) and passes its detections through the
detector faults, in :data:`DETECTOR_ORDER`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from capermoma_bt.faults.base import Fault
from capermoma_bt.perception.detection import Detection, Detector
from capermoma_bt.robot.interface import CameraFrame


class DetectorFault(Fault):
    """A stage of the detector's output."""

    def filter(self, frame: CameraFrame, detections: list[Detection], label: str) -> list[Detection]:
        raise NotImplementedError


class DetectorMiss(DetectorFault):
    """``detector_miss``: each detection is dropped with probability ``p``."""

    def filter(self, frame: CameraFrame, detections: list[Detection], label: str) -> list[Detection]:
        keep = []
        for det in detections:
            if self.rng.random() < float(self.p["p"]):
                self.count += 1
            else:
                keep.append(det)
        return keep


class DetectorFalsePositive(DetectorFault):
    """``detector_false_positive``: with probability ``p`` a frame gets one detection of ``label`` that
    is not there: an elliptical blob in a random box (side up to ``size`` of the image width), with a
    score like a real detection's."""

    def filter(self, frame: CameraFrame, detections: list[Detection], label: str) -> list[Detection]:
        if self.rng.random() >= float(self.p["p"]):
            return detections
        h, w = frame.depth.shape[:2]
        side = max(3, int(round(float(self.p["size"]) * w)))
        bw = int(self.rng.integers(max(2, side // 3), side + 1))
        bh = int(self.rng.integers(max(2, side // 3), side + 1))
        bw, bh = min(bw, w), min(bh, h)
        u0 = int(self.rng.integers(0, w - bw + 1))
        v0 = int(self.rng.integers(0, h - bh + 1))
        score = float(self.rng.uniform(0.4, 0.95))
        vv, uu = np.mgrid[0:h, 0:w]
        cu, cv = u0 + (bw - 1) / 2.0, v0 + (bh - 1) / 2.0
        mask = ((uu - cu) / (bw / 2.0)) ** 2 + ((vv - cv) / (bh / 2.0)) ** 2 <= 1.0
        self.count += 1
        fake = Detection(label=label, score=score, box=(u0, v0, u0 + bw, v0 + bh), mask=mask)
        return sorted([*detections, fake], key=lambda d: -d.score)


#: The order detections pass the stages.
DETECTOR_ORDER = ("detector_miss", "detector_false_positive")


class FaultyDetector(Detector):
    """A detector whose output passes the detector faults; everything else is the wrapped detector's.

    Args:
        inner: the detector plugin's instance.
        stages: the detector faults, in :data:`DETECTOR_ORDER`.
        label: the label a false detection carries (the target's; default the inner detector's first label).
    """

    def __init__(self, inner: Detector, stages: Sequence[DetectorFault], label: str | None = None) -> None:
        # no Detector.__init__: the parameters, labels and generator are the inner detector's
        self.inner = inner
        self.stages = list(stages)
        labels = getattr(inner, "labels", None)
        self.fault_label = label or (labels[0] if labels else "object")

    def __getattr__(self, name: str) -> Any:
        if name == "inner":  # not set yet (copy, pickle): no recursion
            raise AttributeError(name)
        return getattr(self.inner, name)

    @property
    def name(self) -> str:  # type: ignore[override]
        return getattr(self.inner, "name", "detector")

    def detect(self, frame: CameraFrame) -> list[Detection]:
        detections = list(self.inner.detect(frame))
        for stage in self.stages:
            detections = stage.filter(frame, detections, self.fault_label)
        return detections

    def provenance(self) -> dict[str, str]:
        return self.inner.provenance()
