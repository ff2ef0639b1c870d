"""Shortest-path distance fields on a 2-D grid (a wavefront, via scipy's Dijkstra).

Cells are 8-connected; a straight step costs one cell, a diagonal sqrt(2) cells; a diagonal step
needs both cells beside it passable, so a path never cuts an obstacle's corner. Only the bounding
box of the passable cells is turned into a graph, which keeps the graph as small as the explored
area.
"""

from __future__ import annotations

import numpy as np

from capermoma_bt.lazy_modules import lazy_module

sparse = lazy_module("scipy.sparse")
csgraph = lazy_module("scipy.sparse.csgraph")


def nearest_passable(passable: np.ndarray, start_rc, max_radius_cells: int) -> tuple[int, int] | None:
    """The passable cell nearest ``start_rc`` within a square of ``max_radius_cells``, or None."""
    r0, c0 = int(start_rc[0]), int(start_rc[1])
    rows, cols = passable.shape
    if 0 <= r0 < rows and 0 <= c0 < cols and passable[r0, c0]:
        return r0, c0
    lo_r, hi_r = max(r0 - max_radius_cells, 0), min(r0 + max_radius_cells + 1, rows)
    lo_c, hi_c = max(c0 - max_radius_cells, 0), min(c0 + max_radius_cells + 1, cols)
    if lo_r >= hi_r or lo_c >= hi_c:
        return None
    rr, cc = np.nonzero(passable[lo_r:hi_r, lo_c:hi_c])
    if rr.size == 0:
        return None
    d2 = (rr + lo_r - r0) ** 2 + (cc + lo_c - c0) ** 2
    i = int(np.argmin(d2))
    return int(rr[i] + lo_r), int(cc[i] + lo_c)


def distance_field(
    passable: np.ndarray, start_rc, resolution: float = 1.0, start_search_m: float = 0.5, limit_m: float = np.inf
) -> np.ndarray:
    """Path length (m) from ``start_rc`` to every cell through passable cells; inf elsewhere.

    When the start cell itself is not passable (the robot stands inside an inflated margin),
    the nearest passable cell within ``start_search_m`` is used and the straight distance to it
    added.
    """
    out = np.full(passable.shape, np.inf)
    start = nearest_passable(passable, start_rc, int(np.ceil(start_search_m / resolution)))
    if start is None:
        return out
    offset_m = float(np.hypot(start[0] - start_rc[0], start[1] - start_rc[1])) * resolution
    rr, cc = np.nonzero(passable)
    r0, r1, c0, c1 = rr.min(), rr.max() + 1, cc.min(), cc.max() + 1
    sub = passable[r0:r1, c0:c1]
    h, w = sub.shape
    index = np.full((h + 2, w + 2), -1, np.int64)  # padded: neighbours off the box are -1
    inside = np.zeros((h + 2, w + 2), bool)
    inside[1:-1, 1:-1] = sub
    n = int(sub.sum())
    index[inside] = np.arange(n)
    src_r, src_c = np.nonzero(inside)
    src = index[src_r, src_c]
    heads, tails, weights = [], [], []
    for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
        dst = index[src_r + dr, src_c + dc]
        ok = dst >= 0
        if dr and dc:  # no corner cutting
            ok &= inside[src_r + dr, src_c] & inside[src_r, src_c + dc]
        heads.append(src[ok])
        tails.append(dst[ok])
        weights.append(np.full(int(ok.sum()), np.hypot(dr, dc) * resolution))
    heads_a, tails_a, w_a = np.concatenate(heads), np.concatenate(tails), np.concatenate(weights)
    graph = sparse.csr_matrix((w_a, (heads_a, tails_a)), shape=(n, n))
    s = int(index[start[0] - r0 + 1, start[1] - c0 + 1])
    dist = csgraph.dijkstra(graph, directed=False, indices=s, limit=limit_m)
    sub_out = np.full((h + 2, w + 2), np.inf)
    sub_out[inside] = dist
    out[r0:r1, c0:c1] = sub_out[1:-1, 1:-1] + offset_m
    return out
