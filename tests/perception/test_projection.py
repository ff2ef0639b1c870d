import dataclasses

import numpy as np
import pytest

from capermoma_bt.perception import (
    Detection,
    OracleDetector,
    backproject,
    detection_point,
    mask_centroid_point,
    project,
)
from capermoma_bt.perception.synthetic import Box, Sphere, SyntheticScene, default_intrinsics, look_at, render_frame

APPLE = np.array([2.0, 0.1, 0.80])


def frame(eye=(0.6, -0.3, 1.1)):
    scene = SyntheticScene(
        spheres=[Sphere(tuple(APPLE), 0.04, (0.85, 0.1, 0.1), 5, "apple")],
        boxes=[Box((1.7, -0.4, 0.0), (2.3, 0.6, 0.76), (0.5, 0.35, 0.2), 3, "table")],
        room=((-3, -3, 0), (4, 3, 2.5)),
    )
    return render_frame(scene, look_at(eye, APPLE + [0.1, 0.05, 0.0]))


def test_backproject_equations_and_vectorised():
    intr = default_intrinsics(320, 240)
    p = backproject(200.0, 50.0, 2.0, intr)
    assert p == pytest.approx([(200 - intr.cx) * 2 / intr.fx, (50 - intr.cy) * 2 / intr.fy, 2.0])
    pts = backproject(np.array([0.0, intr.cx]), np.array([0.0, intr.cy]), np.array([1.0, 3.0]), intr)
    assert pts.shape == (2, 3) and pts[1] == pytest.approx([0, 0, 3.0])


def test_project_inverts_backproject_in_the_map_frame():
    f = frame()
    rng = np.random.default_rng(0)
    u, v, z = rng.uniform(0, 320, 50), rng.uniform(0, 240, 50), rng.uniform(0.5, 4, 50)
    cam = backproject(u, v, z, f.intrinsics)
    world = cam @ f.T_map_camera[:3, :3].T + f.T_map_camera[:3, 3]
    pu, pv, pz = project(world, f)
    assert np.allclose(pu, u) and np.allclose(pv, v) and np.allclose(pz, z)
    su, sv, sz = project(world[0], f)
    assert isinstance(su, float) and su == pytest.approx(u[0])


def test_detection_point_lies_on_the_apple():
    f = frame()
    det = OracleDetector(labels=["apple"]).detect(f)[0]
    p = detection_point(det, f)
    # Box centre ray, median depth of the visible (front) half: within a radius of the centre.
    assert np.linalg.norm(p - APPLE) < 0.04
    c = mask_centroid_point(det, f)
    assert np.linalg.norm(c - APPLE) < 0.04
    u, v, _ = project(APPLE, f)
    assert det.center() == pytest.approx((u, v), abs=1.0)


def test_nan_and_missing_depth():
    f = frame()
    det = OracleDetector(labels=["apple"]).detect(f)[0]
    depth = f.depth.copy()
    depth[det.mask] = np.nan
    blind = dataclasses.replace(f, depth=depth)
    assert detection_point(det, blind) is None
    assert mask_centroid_point(det, blind) is None
    # Most pixels invalid: the remaining ones still give the point.
    depth = f.depth.copy()
    vv, uu = np.nonzero(det.mask)
    depth[vv[::2], uu[::2]] = np.nan
    holes = dataclasses.replace(f, depth=depth)
    assert np.linalg.norm(detection_point(det, holes) - APPLE) < 0.04
    empty = Detection("apple", 0.5, (0, 0, 1, 1), np.zeros_like(det.mask))
    assert detection_point(empty, f) is None
