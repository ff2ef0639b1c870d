"""The pads' depth for a width, and grasps moved so that the closed pads meet the closing centre."""

from __future__ import annotations

import numpy as np
import pytest

from capermoma_bt.grasping import GraspCandidate
from capermoma_bt.grasping.pads import PAD_DEPTH_BIAS, centred_on_pads, pad_center_depth


def top_grasp(center, score: float = 1.0) -> GraspCandidate:
    """A grasp from above at ``center`` (palm 4.5 cm above it, closing along map y)."""
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2] = [-1, 0, 0], [0, 1, 0], [0, 0, -1]
    pose[:3, 3] = np.asarray(center, float) + [0, 0, 0.045]
    return GraspCandidate(pose, 0.08, score, pose[:3, 2].copy(), 1.0, {"center_depth": 0.045})


def test_pad_depth_follows_the_hands_linkage():
    # hsrb_facts.md: fingertips 0.094 m in front of the palm closed, 0.046 m fully open (0.137 m apart)
    assert pad_center_depth(0.0) == pytest.approx(0.094)
    assert pad_center_depth(0.137) == pytest.approx(0.046, abs=0.0015)
    assert pad_center_depth(0.075) == pytest.approx(0.0836, abs=0.0005)  # the apple


def test_centred_grasp_backs_the_palm_off_to_the_closed_pads():
    g = top_grasp([1.0, 0.0, 0.6])  # closing centre 4.5 cm below the palm
    c = centred_on_pads(g)  # width 0.08 - 2 x 5 mm margin: 0.07 m between the pads
    assert np.allclose(c.center, g.center)
    assert np.allclose(c.pose[:3, :3], g.pose[:3, :3])
    depth = pad_center_depth(0.07) - PAD_DEPTH_BIAS  # the pads' centre a little beyond the closing centre
    assert c.details["center_depth"] == pytest.approx(depth)
    assert c.position[2] - g.position[2] == pytest.approx(depth - 0.045)


def test_centred_grasp_keeps_the_closed_pads_above_the_support():
    g = top_grasp([1.0, 0.0, 0.52])  # a flat object 2 cm above the table at 0.5 m
    c = centred_on_pads(g, support=0.50, clearance=0.005)
    # the palm points down: backing it off raises the pads by the extra depth
    pad_bottom = c.center[2] + (c.details["center_depth"] - pad_center_depth(0.07)) - 0.045 / 2.0
    assert pad_bottom == pytest.approx(0.505)
    free = centred_on_pads(top_grasp([1.0, 0.0, 0.6]), support=0.50)  # far above: no change
    assert free.details["center_depth"] == pytest.approx(pad_center_depth(0.07) - PAD_DEPTH_BIAS)
