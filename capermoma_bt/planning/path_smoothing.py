"""Making a planner's polyline short and smooth on the grid: greedy and random shortcuts, Chaikin corner cutting.

Every new segment is checked against the grid (:class:`~capermoma_bt.planning.path2d.GridChecker`),
so the result stays as collision-free as the input.
"""

from __future__ import annotations

import numpy as np

from capermoma_bt.planning.path2d import GridChecker


def shortcut(points: np.ndarray, grid: GridChecker) -> np.ndarray:
    """Greedy shortcutting: from each kept waypoint jump to the farthest one in straight sight."""
    pts = np.asarray(points, dtype=float)
    out = [pts[0]]
    i = 0
    while i < len(pts) - 1:
        j = len(pts) - 1
        while j > i + 1 and not grid.segment_free(pts[i], pts[j]):
            j -= 1
        out.append(pts[j])
        i = j
    return np.array(out)


def random_shortcuts(
    points: np.ndarray,
    grid: GridChecker,
    rng: np.random.Generator,
    attempts: int = 80,
) -> np.ndarray:
    """Shortcuts between random points anywhere on the path (not only its vertices).

    Two arc-length positions are drawn; if the straight segment between them is free, it
    replaces the stretch between them. This is what lets a path with far-off RRT vertices
    tighten around a corner; the greedy vertex pass alone cannot.
    """
    pts = np.asarray(points, dtype=float)
    for _ in range(attempts):
        cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
        total = float(cum[-1])
        s1, s2 = np.sort(rng.uniform(0.0, total, 2))
        if s2 - s1 < 2.0 * grid.res:
            continue
        i1 = int(np.clip(np.searchsorted(cum, s1, side="right") - 1, 0, len(pts) - 2))
        i2 = int(np.clip(np.searchsorted(cum, s2, side="right") - 1, 0, len(pts) - 2))
        if i1 == i2:
            continue  # on one segment already straight
        p1 = pts[i1] + (s1 - cum[i1]) / max(cum[i1 + 1] - cum[i1], 1e-12) * (pts[i1 + 1] - pts[i1])
        p2 = pts[i2] + (s2 - cum[i2]) / max(cum[i2 + 1] - cum[i2], 1e-12) * (pts[i2 + 1] - pts[i2])
        if grid.segment_free(p1, p2):
            pts = np.vstack([pts[: i1 + 1], p1, p2, pts[i2 + 1 :]])
    return pts


def chaikin_smooth(points: np.ndarray, grid: GridChecker, iterations: int = 3) -> np.ndarray:
    """Corner cutting (1/4, 3/4) that keeps a corner wherever its cut would hit the grid.

    Cutting the corner at ``p_i`` replaces it by ``R = p_i + (p_{i-1} - p_i)/4`` and
    ``Q = p_i + (p_{i+1} - p_i)/4``; only the new segment R-Q needs a check, the rest lies on
    the old segments. The ends stay where they are.
    """
    pts = np.asarray(points, dtype=float)
    for _ in range(iterations):
        if len(pts) < 3:
            break
        out = [pts[0]]
        for i in range(1, len(pts) - 1):
            r = pts[i] + 0.25 * (pts[i - 1] - pts[i])
            q = pts[i] + 0.25 * (pts[i + 1] - pts[i])
            if grid.segment_free(r, q):
                out.extend([r, q])
            else:
                out.append(pts[i])
        out.append(pts[-1])
        pts = np.array(out)
    # drop (near-)duplicate points the cutting can leave on short segments
    keep = [0] + [k for k in range(1, len(pts)) if np.linalg.norm(pts[k] - pts[k - 1]) > 1e-6]
    return pts[keep]
