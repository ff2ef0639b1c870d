"""Mapping algorithms: occupancy grid, frontiers, next-best view, targeted TSDF.

Plain functions and classes over numpy, scipy, OpenCV and open3d (no tree, no simulator).
"""

import importlib

from capermoma_bt.mapping.costfield import distance_field, nearest_passable
from capermoma_bt.mapping.frontiers import Frontier, find_frontiers, frontier_mask, grid_frontiers
from capermoma_bt.mapping.nbv import NBVResult, best_heading, next_best_view, ray_gains
from capermoma_bt.mapping.occupancy import OccupancyGrid, disk_kernel, inflate_mask

_LAZY_TSDF = ("IntegrationReport", "MapperSettings", "SurfaceStats", "TargetMapper")


def __getattr__(name: str):
    # open3d takes about a second to import: load the TSDF module only when it is used.
    if name in _LAZY_TSDF:
        return getattr(importlib.import_module("capermoma_bt.mapping.tsdf"), name)
    raise AttributeError(f"module 'capermoma_bt.mapping' has no attribute {name!r}")


__all__ = [
    "distance_field",
    "nearest_passable",
    "Frontier",
    "find_frontiers",
    "frontier_mask",
    "grid_frontiers",
    "NBVResult",
    "best_heading",
    "next_best_view",
    "ray_gains",
    "OccupancyGrid",
    "disk_kernel",
    "inflate_mask",
    "IntegrationReport",
    "MapperSettings",
    "SurfaceStats",
    "TargetMapper",
]
