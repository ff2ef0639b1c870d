"""Perception algorithms: detectors, entropy head movement, projection and target tracking.

Plain functions and classes over numpy and OpenCV (no tree, no simulator).
"""

from capermoma_bt.perception.color import DEFAULT_COLOR_TABLE, ColorDetector
from capermoma_bt.perception.detection import Detection, Detector, box_from_mask
from capermoma_bt.perception.entropy import (
    EntropyHeadPolicy,
    cell_angles,
    grid_entropies,
    image_entropy,
    interpolate_angle,
)
from capermoma_bt.perception.oracle import OracleDetector
from capermoma_bt.perception.projection import (
    backproject,
    depth_to_points,
    detection_point,
    in_image,
    mask_centroid_point,
    project,
    transform_points,
)
from capermoma_bt.perception.tracking import Hypothesis, TargetTracker, TrackUpdate

__all__ = [
    "DEFAULT_COLOR_TABLE",
    "ColorDetector",
    "Detection",
    "Detector",
    "box_from_mask",
    "EntropyHeadPolicy",
    "cell_angles",
    "grid_entropies",
    "image_entropy",
    "interpolate_angle",
    "OracleDetector",
    "backproject",
    "depth_to_points",
    "detection_point",
    "in_image",
    "mask_centroid_point",
    "project",
    "transform_points",
    "Hypothesis",
    "TargetTracker",
    "TrackUpdate",
]
