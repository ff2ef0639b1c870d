"""Reachability of the HSR's arm: the sampled 6-D map, its inverse onto the floor, base placement."""

from capermoma_bt.reachability.binning import MapGrid, palm_rpy, rpy_to_palm_rotation
from capermoma_bt.reachability.placement import (
    PlacementChoice,
    PlacementResult,
    PlacementWeights,
    footprint_free,
    place_base,
)
from capermoma_bt.reachability.reachability_map import ReachabilityMap, build_reachability_map, sample_arm
from capermoma_bt.reachability.store import default_map

__all__ = [
    "MapGrid",
    "PlacementChoice",
    "PlacementResult",
    "PlacementWeights",
    "ReachabilityMap",
    "build_reachability_map",
    "default_map",
    "footprint_free",
    "palm_rpy",
    "place_base",
    "rpy_to_palm_rotation",
    "sample_arm",
]
