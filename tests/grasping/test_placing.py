"""Place poses for a held grasp, and whether a point rests in a place region."""

from __future__ import annotations

import numpy as np
import pytest

from capermoma_bt.grasping import GraspCandidate
from capermoma_bt.grasping.placing import RELEASE_CLEARANCE, in_region, place_poses


def top_grasp(center, score: float = 1.0) -> GraspCandidate:
    """A grasp from above at ``center`` (palm 4.5 cm above it, closing along map y)."""
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2] = [-1, 0, 0], [0, 1, 0], [0, 0, -1]
    pose[:3, 3] = np.asarray(center, float) + [0, 0, 0.045]
    return GraspCandidate(pose, 0.08, score, pose[:3, 2].copy(), 1.0, {"center_depth": 0.045})


def test_place_region_respects_its_yaw_and_surface():
    target = {"center": (2.0, 1.0), "size": (0.3, 0.1), "yaw": np.pi / 2, "height": 0.45}
    assert in_region(np.array([2.0, 1.14, 0.47]), target, margin=0.0)  # along the region's long side
    assert not in_region(np.array([2.14, 1.0, 0.47]), target, margin=0.0)  # across it: outside
    assert not in_region(np.array([2.0, 1.0, 0.30]), target)  # under the surface


def test_place_poses_keep_the_grasp_upright_over_the_spot_at_the_surface():
    g = top_grasp([1.0, 0.0, 0.6])  # object centre at 0.6, picked from a support at 0.55
    poses = place_poses(g, support=0.55, region_center=np.array([2.0, 1.0]), surface_height=0.75, yaws=(0.0, np.pi / 2))
    assert len(poses) == 2
    for T in poses:
        assert T[2, 3] == pytest.approx(0.75 + (g.pose[2, 3] - 0.55) + RELEASE_CLEARANCE)
        assert np.allclose(T[:3, 2], [0.0, 0.0, -1.0])  # still approaching from above
        assert np.allclose(T[:2, 3], [2.0, 1.0])  # the palm is right above the object's centre
    assert np.allclose(poses[1][:3, 1], [-1.0, 0.0, 0.0])  # a quarter turn about the vertical
