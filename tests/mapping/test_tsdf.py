import dataclasses

import numpy as np
import pytest

from capermoma_bt.mapping import MapperSettings, TargetMapper
from capermoma_bt.perception.synthetic import Box, Sphere, SyntheticScene, look_at, render_frame

C = np.array([1.5, 0.0, 0.80])
R = 0.05


def scene():
    return SyntheticScene(
        spheres=[Sphere(tuple(C), R, (0.85, 0.1, 0.1), 5, "apple")],
        boxes=[Box((1.2, -0.3, 0.0), (1.8, 0.3, 0.75), (0.5, 0.35, 0.2), 3, "table")],
        room=((-2, -2, 0), (3, 2, 2.5)),
    )


def views(n=5, dist=0.9, height=1.1):
    """Camera poses on an arc around the apple, all looking at it."""
    out = []
    for a in np.linspace(-0.8, 0.8, n):
        eye = C + [-dist * np.cos(a), dist * np.sin(a), height - C[2]]
        out.append(look_at(eye, C))
    return out


def mapped(n=5):
    sc = scene()
    m = TargetMapper()
    frames = [render_frame(sc, T, stamp=i) for i, T in enumerate(views(n))]
    for f in frames:
        rep = m.integrate(f, f.segmentation == 5)
        assert rep.target_pixels > 100 and rep.scene_pixels > 1000
    return m, frames


def test_target_cloud_lies_on_the_sphere_with_outward_normals():
    m, _ = mapped()
    pts, nrm = m.target_cloud()
    assert len(pts) > 500 and nrm.shape == pts.shape
    r = np.linalg.norm(pts - C, axis=1)
    assert np.abs(r - R).max() < 0.005
    outward = ((pts - C) / r[:, None] * nrm).sum(axis=1)
    assert np.percentile(outward, 5) > 0.8 and np.median(outward) > 0.95
    assert np.allclose(np.linalg.norm(nrm, axis=1), 1.0)
    assert m.target_colors().shape == pts.shape


def test_pixels_outside_the_mask_are_not_integrated():
    m, frames = mapped(3)
    pts, _ = m.target_cloud()
    # Nothing of the table top (z = 0.75) or of the walls: every point is on the sphere.
    assert np.all(np.linalg.norm(pts - C, axis=1) < R + 0.006)
    # A loose mask that also covers the wall seen above the apple: that depth is far from the
    # apple's median depth and is dropped by the depth band; the apple alone is integrated.
    f = frames[0]
    loose = f.segmentation == 5
    vv, uu = np.nonzero(loose)
    loose[vv.min() - 8 : vv.min(), uu.min() : uu.max() + 1] = True
    assert np.nanmin(f.depth[vv.min() - 8 : vv.min() - 2, uu.min() : uu.max() + 1]) > 1.2  # apple at ~0.9 m
    only = TargetMapper()
    only.integrate(f, loose, scene=False)
    p2, _ = only.target_cloud()
    assert len(p2) > 50 and np.all(np.linalg.norm(p2 - C, axis=1) < R + 0.006)


def test_scene_cloud_has_the_table_and_the_walls():
    m, _ = mapped(3)
    pts, nrm = m.scene_cloud()
    assert len(pts) > 1000 and nrm.shape == pts.shape
    on_table_top = (np.abs(pts[:, 2] - 0.75) < 0.02) & (np.abs(pts[:, 0] - 1.5) < 0.25) & (np.abs(pts[:, 1]) < 0.25)
    assert on_table_top.sum() > 20
    top_normals = nrm[on_table_top]
    assert np.median(top_normals[:, 2]) > 0.9
    coarse, _ = m.scene_cloud(voxel=0.05)
    assert 0 < len(coarse) < len(pts)


def test_nan_depth_and_empty_masks():
    sc = scene()
    f = render_frame(sc, views(1)[0])
    depth = f.depth.copy()
    depth[f.segmentation == 5] = np.nan
    m = TargetMapper()
    rep = m.integrate(dataclasses.replace(f, depth=depth), f.segmentation == 5)
    assert rep.target_pixels == 0
    assert m.integrate(f, None).target_pixels == 0
    pts, nrm = m.target_cloud()
    assert pts.shape == (0, 3) and nrm.shape == (0, 3)
    s = m.observed_surface()
    assert s.points == 0 and s.views == 0 and not m.sufficient()


def test_sufficiency_needs_points_views_and_spread():
    sc = scene()
    one = TargetMapper()
    f = render_frame(sc, views(1)[0])
    for _ in range(4):  # the same view four times: points and views but no spread
        one.integrate(f, f.segmentation == 5, scene=False)
    s = one.observed_surface()
    assert s.views == 4 and s.view_spread_deg == pytest.approx(0.0, abs=1e-3) and s.points > 300
    assert not one.sufficient(min_points=300, min_views=3, min_view_angle_spread_deg=15)
    m, _ = mapped(5)
    s = m.observed_surface()
    # Arc from -0.8 to 0.8 rad at the same elevation: the view spread is about 1.6 rad.
    assert s.views == 5 and 80.0 < s.view_spread_deg < 95.0
    assert s.extent == pytest.approx([2 * R * 0.8, 2 * R, 2 * R * 0.8], abs=0.03)
    assert np.linalg.norm(s.center - C) < 0.02
    assert m.sufficient(min_points=300, min_views=3, min_view_angle_spread_deg=15)
    assert 0.2 < s.normal_coverage < 0.9
    assert not m.sufficient(min_normal_coverage=0.95)


def test_the_same_frames_give_the_same_clouds_in_the_same_order():
    # open3d's CPU hash map hands out block slots in the order its threads insert them, so its own
    # extraction comes out in another point order from volume to volume (issue 12); the mapper's
    # clouds are in a canonical order, so that a grasp sampler drawing indices from them is seeded
    # by the data and the seed alone.
    sc = scene()
    frames = [render_frame(sc, T, stamp=i) for i, T in enumerate(views(5))]
    clouds = []
    for _ in range(3):
        m = TargetMapper()
        for f in frames:
            m.integrate(f, f.segmentation == 5)
        pts, nrm = m.target_cloud()
        spts, snrm = m.scene_cloud()
        clouds.append((pts.tobytes(), nrm.tobytes(), m.target_colors().tobytes(), spts.tobytes(), snrm.tobytes()))
        order = np.lexsort((pts[:, 2], pts[:, 1], pts[:, 0]))
        assert np.array_equal(order, np.arange(len(pts)))
    assert clouds[0] == clouds[1] == clouds[2]


def test_grids_that_start_small_grow_and_give_the_same_clouds():
    # the grids start with a small block capacity (allocating 20000 blocks took seconds); open3d
    # grows them when a frame touches more blocks, and the voxels come out the same
    sc = scene()
    frames = [render_frame(sc, T, stamp=i) for i, T in enumerate(views(5))]
    clouds = []
    for capacity in (2, 20000):
        m = TargetMapper(MapperSettings(scene_block_count=capacity, target_block_count=capacity))
        for f in frames:
            m.integrate(f, f.segmentation == 5)
        pts, nrm = m.target_cloud()
        spts, snrm = m.scene_cloud()
        coarse, _ = m.scene_cloud(voxel=0.05)
        clouds.append((pts.tobytes(), nrm.tobytes(), spts.tobytes(), snrm.tobytes(), coarse.tobytes()))
        assert len(spts) > 1000 and len(pts) > 500
        # the small grids really had to grow
        assert m._scene.hashmap().size() > 2 and m._target.hashmap().size() > 2  # noqa: SLF001
    assert clouds[0] == clouds[1]
