"""Grasp synthesis on synthetic clouds: an apple, a mustard box and a mug on a table."""

from __future__ import annotations

import numpy as np
import pytest

from capermoma_bt.grasping import (
    AboveSurface,
    ApproachCone,
    GraspCandidate,
    HandGeometry,
    synthesize_grasps,
    synthesize_grasps_detailed,
)
from capermoma_bt.grasping.candidates import (
    REASON_CONSTRAINED_OUT,
    REASON_NO_ANTIPODAL,
    REASON_NO_COLLISION_FREE,
    REASON_TOO_FEW_POINTS,
)

from .synthetic_clouds import TABLE_Z, box_cloud, cylinder_cloud, sphere_cloud, table_cloud

HAND = HandGeometry()
SAMPLES = 60


@pytest.fixture(scope="module")
def table():
    return table_cloud()


def _run(cloud, table, seed=0, **kw):
    pts, nrm = cloud
    return synthesize_grasps_detailed(
        pts,
        nrm,
        table,
        rng=np.random.default_rng(seed),
        num_samples=SAMPLES,
        approach_constraints=[AboveSurface(TABLE_Z)],
        **kw,
    )


@pytest.fixture(scope="module")
def results(table):
    return {
        "sphere": _run(sphere_cloud(), table),
        "box": _run(box_cloud(), table),
        "cylinder": _run(cylinder_cloud(), table),
    }


@pytest.mark.parametrize("name", ["sphere", "box", "cylinder"])
def test_candidates_exist_and_are_sound(results, name):
    res = results[name]
    assert res.reason is None
    assert 1 <= len(res.candidates) <= 10
    scores = [c.score for c in res.candidates]
    assert scores == sorted(scores, reverse=True)
    for c in res.candidates:
        assert isinstance(c, GraspCandidate)
        assert HAND.min_width <= c.width <= HAND.max_opening
        rot = c.pose[:3, :3]
        np.testing.assert_allclose(rot.T @ rot, np.eye(3), atol=1e-9)
        assert np.linalg.det(rot) == pytest.approx(1.0)
        np.testing.assert_allclose(c.approach, c.pose[:3, 2])
        assert 0.0 < c.antipodal_quality <= 1.0
        # no solid part of the open hand below the table top (1 mm tolerance)
        assert HAND.box_corners_world(c.pose)[:, 2].min() >= TABLE_Z - 1e-3


@pytest.mark.parametrize("name", ["sphere", "box", "cylinder"])
def test_no_hand_volume_contains_a_table_point(results, table, name):
    for c in results[name].candidates:
        local = (table - c.pose[:3, 3]) @ c.pose[:3, :3]
        for lo, hi in HAND.collision_boxes(center_y=0.0):
            inside = np.all((local >= lo) & (local <= hi), axis=1)
            assert not inside.any()


def test_sphere_grasps_are_centred(results):
    centre = np.array([0.8, 0.1, TABLE_Z + 0.0375])
    for c in results["sphere"].candidates:
        # distance of the centre from the closing line (through the pad centre, along y)
        v = centre - c.center
        off_axis = v - (v @ c.closing_axis) * c.closing_axis
        assert np.linalg.norm(off_axis) < 0.01
        assert c.width == pytest.approx(0.075 + 2 * HAND.width_margin, abs=0.01)


def test_deterministic_with_seed(table):
    a = _run(sphere_cloud(), table, seed=3).candidates
    b = _run(sphere_cloud(), table, seed=3).candidates
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x.pose, y.pose)
        assert x.score == y.score


def test_box_wider_than_hand_is_grasped_across_its_narrow_side(results):
    # mustard 0.058 x 0.095 x 0.19: the 0.19 side never fits, every width is one of the two others
    for c in results["box"].candidates:
        assert c.width < 0.135
        assert min(abs(c.width - 0.058), abs(c.width - 0.095)) < 0.03


def test_empty_and_tiny_clouds_give_reason(table):
    rng = np.random.default_rng(0)
    assert synthesize_grasps(np.zeros((0, 3)), None, table, rng=rng) == []
    res = synthesize_grasps_detailed(np.zeros((0, 3)), None, table, rng=rng)
    assert res.candidates == [] and res.reason == REASON_TOO_FEW_POINTS and not res
    tiny = sphere_cloud()[0][:5]
    assert synthesize_grasps_detailed(tiny, None, table, rng=rng).reason == REASON_TOO_FEW_POINTS


def test_object_too_big_for_the_hand_has_no_grasp(table):
    pts, nrm = box_cloud(size=(0.30, 0.30, 0.30), spacing=0.01)
    res = synthesize_grasps_detailed(pts, nrm, table, rng=np.random.default_rng(0), num_samples=30)
    assert res.candidates == []
    assert res.reason in (REASON_NO_COLLISION_FREE, REASON_NO_ANTIPODAL)


def test_single_sheet_is_not_antipodal():
    # a one-sided patch: contacts on both fingers would be the same points with one normal
    g = np.arange(-0.03, 0.0301, 0.004)
    gx, gy = np.meshgrid(g, g)
    pts = np.column_stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)])
    nrm = np.tile([0.0, 0.0, 1.0], (len(pts), 1))
    res = synthesize_grasps_detailed(pts, nrm, None, rng=np.random.default_rng(0), num_samples=40)
    assert res.candidates == []
    assert res.reason == REASON_NO_ANTIPODAL


def test_approach_cone_constraint(table):
    pts, nrm = cylinder_cloud()
    res = synthesize_grasps_detailed(
        pts,
        nrm,
        table,
        rng=np.random.default_rng(0),
        num_samples=SAMPLES,
        approach_constraints=[ApproachCone((0.0, 0.0, -1.0), np.deg2rad(20))],
    )
    assert res.candidates
    for c in res.candidates:
        assert c.approach[2] <= -np.cos(np.deg2rad(20)) + 1e-9
    impossible = synthesize_grasps_detailed(
        pts,
        nrm,
        table,
        rng=np.random.default_rng(0),
        num_samples=SAMPLES,
        approach_constraints=[ApproachCone((0.0, 0.0, 1.0), np.deg2rad(10))],
    )
    assert impossible.reason == REASON_CONSTRAINED_OUT


def test_estimated_normals_work_too(table):
    pts, _ = sphere_cloud()
    res = synthesize_grasps_detailed(
        pts,
        None,
        table,
        rng=np.random.default_rng(0),
        num_samples=SAMPLES,
        approach_constraints=[AboveSurface(TABLE_Z)],
    )
    assert res.candidates


def test_flipped_twin():
    pose = np.eye(4)
    pose[:3, 3] = [1, 2, 3]
    c = GraspCandidate(pose, 0.05, 0.7, pose[:3, 2].copy(), 0.9, {"center_depth": 0.045})
    f = c.flipped()
    np.testing.assert_allclose(f.pose[:3, 2], c.pose[:3, 2])
    np.testing.assert_allclose(f.pose[:3, 1], -c.pose[:3, 1])
    np.testing.assert_allclose(f.center, c.center)
    assert f.details["flipped"] == 1.0 and f.flipped().details["flipped"] == 0.0
    np.testing.assert_allclose(c.pregrasp_pose(0.1)[:3, 3], [1, 2, 2.9])
