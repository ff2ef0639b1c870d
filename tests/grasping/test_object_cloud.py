"""Symmetry completion and the support height, on synthetic clouds."""

from __future__ import annotations

import numpy as np
import pytest

from capermoma_bt.grasping.object_cloud import complete_by_symmetry, support_height


def test_symmetry_completion_recovers_a_spheres_centre():
    rng = np.random.default_rng(0)
    d = rng.normal(size=(2000, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    d = d[d[:, 0] < 0.0]  # the half seen from -x
    pts = np.array([2.0, 1.0, 0.5]) + 0.04 * d
    full, normals = complete_by_symmetry(pts, d, viewpoint_xy=(0.0, 1.0), percentile=100.0)
    assert len(full) == 2 * len(pts)
    assert np.allclose(full.mean(axis=0), [2.0, 1.0, 0.5], atol=0.002)
    assert np.allclose(np.linalg.norm(normals, axis=1), 1.0)


def test_support_height_from_the_table_under_the_object():
    table = np.column_stack([np.random.default_rng(1).uniform(0.8, 1.2, (400, 2)), np.full(400, 0.5)])
    obj = np.array([[1.0, 1.0, 0.52], [1.0, 1.0, 0.58], [1.02, 1.0, 0.55]])
    assert support_height(obj, table) == pytest.approx(0.5)
    assert support_height(obj, np.zeros((0, 3))) == pytest.approx(0.51)
