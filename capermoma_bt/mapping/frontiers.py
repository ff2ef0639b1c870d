"""Frontiers: known-free cells next to unknown ones, grouped into clusters.

A frontier cell is a free cell with at least one unknown cell among its 8 neighbours (Yamauchi's
frontier definition). Frontier cells are grouped by 8-connected components; clusters smaller than
``min_size`` cells are noise (a single unknown cell inside a free area) and dropped.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from capermoma_bt.lazy_modules import lazy_module

cv2 = lazy_module("cv2")

_NEIGHBOURS8 = np.ones((3, 3), np.uint8)


@dataclass(frozen=True, eq=False)
class Frontier:
    """One frontier cluster.

    Attributes:
        cells: ``(N, 2)`` int cells ``(row, col)``.
        centroid: ``(x, y)`` map position of the cells' mean centre.
        size: Number of cells.
    """

    cells: np.ndarray = field(repr=False)
    centroid: np.ndarray
    size: int

    def length_m(self, resolution: float) -> float:
        return self.size * resolution


def frontier_mask(free: np.ndarray, unknown: np.ndarray) -> np.ndarray:
    """Free cells with an unknown 8-neighbour."""
    near_unknown = cv2.dilate(unknown.astype(np.uint8), _NEIGHBOURS8).astype(bool)
    return free & near_unknown


def find_frontiers(
    free: np.ndarray, unknown: np.ndarray, resolution: float, origin, min_size: int = 5
) -> list[Frontier]:
    """Frontier clusters, largest first (ties: lower row, then column, of the first cell)."""
    mask = frontier_mask(free, unknown)
    if not mask.any():
        return []
    n, labels = cv2.connectedComponents(mask.astype(np.uint8), connectivity=8)
    rows, cols = np.nonzero(labels)
    ids = labels[rows, cols]
    order = np.argsort(ids, kind="stable")
    rows, cols, ids = rows[order], cols[order], ids[order]
    splits = np.flatnonzero(np.diff(ids)) + 1
    origin = np.asarray(origin, float)
    out = []
    for r, c in zip(np.split(rows, splits), np.split(cols, splits), strict=True):
        if r.size < min_size:
            continue
        cells = np.stack([r, c], axis=1)
        centroid = origin + (np.array([c.mean(), r.mean()]) + 0.5) * resolution
        out.append(Frontier(cells, centroid, int(r.size)))
    out.sort(key=lambda f: (-f.size, int(f.cells[0, 0]), int(f.cells[0, 1])))
    return out


def grid_frontiers(grid, min_size: int = 5) -> list[Frontier]:
    """:func:`find_frontiers` of an :class:`~capermoma_bt.mapping.occupancy.OccupancyGrid`."""
    return find_frontiers(grid.free(), grid.unknown(), grid.resolution, grid.origin, min_size)
