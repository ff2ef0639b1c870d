"""What a single view of an object leaves out, filled in: its unseen back and the surface it stands on.

Point-cloud geometry over numpy for the grasp planner: :func:`complete_by_symmetry` mirrors the
seen surface about a vertical plane behind it, :func:`support_height` finds the supporting face in
the scene cloud around the object.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def complete_by_symmetry(
    points: np.ndarray, normals: np.ndarray, viewpoint_xy: Sequence[float], percentile: float = 90.0
) -> tuple[np.ndarray, np.ndarray]:
    """The cloud plus its mirror image about a vertical plane behind the seen surface.

    A single viewpoint sees the front of an object; the back is unknown, and a grasp planner that
    takes unknown for empty centres its grasps on the visible cap (the thesis' "object rolls away"
    failure: the fingers close in front of a sphere's centre). Household objects are mostly
    symmetric about a vertical plane through their centre facing the viewer (Bohg et al., "Mind the
    gap", ICRA 2011); for a convex object seen from one side, that plane runs along the seen
    surface's far rim, which is where the visible points' depth along the horizontal viewing
    direction peaks. The plane is put at the ``percentile`` of those depths (robust to the rim's
    noise) and the points and normals are mirrored about it.

    Args:
        points, normals: ``(N, 3)`` target surface and outward normals, map frame.
        viewpoint_xy: where the object was seen from (the camera's or the base's x, y).
        percentile: the depth percentile the plane goes through.
    """
    pts = np.asarray(points, float)
    nrm = np.asarray(normals, float)
    if len(pts) == 0:
        return pts, nrm
    view = pts.mean(axis=0)[:2] - np.asarray(viewpoint_xy, float)[:2]
    norm = float(np.linalg.norm(view))
    if norm < 1e-6:
        return pts, nrm
    v = np.array([view[0] / norm, view[1] / norm, 0.0])
    depth = pts @ v
    plane = float(np.percentile(depth, percentile))
    mirrored = pts + (2.0 * (plane - depth))[:, None] * v[None, :]
    mirrored_n = nrm - (2.0 * (nrm @ v))[:, None] * v[None, :]
    return np.vstack([pts, mirrored]), np.vstack([nrm, mirrored_n])


def support_height(object_points: np.ndarray, scene_points: np.ndarray, radius: float = 0.25) -> float:
    """Height of the surface the object stands on, from the scene cloud around and below it.

    Among the scene points within ``radius`` (xy) of the object's centroid and below the object's
    lowest point plus 2 cm, the densest 1 cm layer is the supporting face (a table top dominates
    them; the sides of the neighbours do not); its 90th percentile is the height. Not capped at the
    object's lowest seen point: seen from above, that is the side of the object, centimetres above
    the table. The lowest point minus 1 cm when there are too few scene points.
    """
    obj = np.asarray(object_points, float)
    scene = np.asarray(scene_points, float).reshape(-1, 3)
    low = float(obj[:, 2].min())
    c = obj.mean(axis=0)
    if len(scene):
        near = scene[(np.hypot(scene[:, 0] - c[0], scene[:, 1] - c[1]) < radius) & (scene[:, 2] < low + 0.02)]
        if len(near) >= 10:
            z = near[:, 2]
            bins = np.floor(z / 0.01).astype(int)
            values, counts = np.unique(bins, return_counts=True)
            # the densest layer with its upper neighbour (a face's points straddle a bin edge)
            score = counts + np.array([counts[values == v + 1].sum() for v in values])
            top = values[int(np.argmax(score))]
            layer = z[(bins >= top) & (bins <= top + 1)]
            return float(np.percentile(layer, 90))
    return low - 0.01
