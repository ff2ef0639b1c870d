"""Where the HSR's finger pads close: their depth in front of the palm, and grasps moved to meet them.

The hand is a parallel linkage: closing swings the pads forward along the palm's +z, so an object
is held at the pads' depth *for its width*. :func:`centred_on_pads` moves a grasp candidate's palm so
that the closed pads meet its closing centre (and clear the support). Plain numpy.
"""

from __future__ import annotations

import math

import numpy as np

from capermoma_bt.grasping.candidates import GraspCandidate
from capermoma_bt.grasping.hand import HSR_HAND

#: Extent of a finger pad across the fingers (palm x) and its thickness behind the contact face (m).
PAD_SIZE_X, PAD_THICKNESS = 0.028, 0.010
#: The HSR hand as a parallel linkage (hsrb_facts.md): the pads are ``FINGER_LINK`` from their pivots
#: (fitted to "0.137 m apart at hand_motor 1.24, 0.072 m at 0.5"), and the fingertips sit
#: ``PAD_DEPTH_CLOSED`` in front of the palm when closed (0.046 m when fully open). Closing swings the
#: pads forward along palm +z: an object is held at the pads' depth *for its width*, not at the
#: depth where the open pads were.
FINGER_LINK = 0.073
PAD_DEPTH_CLOSED = 0.094
#: Length of a pad along palm z (m): its far edge reaches half of it beyond the pad's centre.
PAD_LENGTH = 0.045
#: How much deeper than the grasp's closing centre the pads' centre is put (m). The closing centre
#: comes from the seen surface, and its error lies mostly toward the viewer: seen from one side, an
#: object's map is a cap, centred centimetres in front of the object's true centre (3 cm in our
#: trials). Flat pads hold wherever the object's widest section lies between their edges, so the
#: planned centre goes 5 mm inside the pads' near edge and the true one may lie up to 4 cm beyond it.
PAD_DEPTH_BIAS = PAD_LENGTH / 2.0 - 0.005


def pad_center_depth(width: float) -> float:
    """Depth of the pads' centre in front of the palm (along palm +z) with the pads ``width`` apart."""
    half = min(max(float(width), 0.0) / 2.0, FINGER_LINK)
    return PAD_DEPTH_CLOSED - FINGER_LINK * (1.0 - math.sqrt(1.0 - (half / FINGER_LINK) ** 2))


def centred_on_pads(
    grasp: GraspCandidate,
    support: float | None = None,
    clearance: float = 0.005,
    width_margin: float = HSR_HAND.width_margin,
    depth_bias: float = PAD_DEPTH_BIAS,
) -> GraspCandidate:
    """The grasp with the palm moved along its approach so that the closed pads meet the closing centre.

    A grasp candidate puts the object's closing centre (where the contacts face the fingers
    squarely: a sphere's equator) at ``details["center_depth"]`` in front of the palm, where the
    open pads are. The fingers swing forward as they close, and at the object's width their pads sit
    ``pad_center_depth(width)`` deep: up to 4 cm further. Left as it is, the pads close beyond the
    equator, on a chord, and the squeeze wedges the object out of the hand (or the fingertips strike
    the table first). So the palm is backed off by the difference, less ``depth_bias`` (the pads'
    centre goes that much deeper than the closing centre: see :data:`PAD_DEPTH_BIAS`), keeping the
    closing centre and the hand's orientation. With ``support`` (the height of the surface the object
    stands on), it is backed off further where needed so that the closed pads' lowest corner stays
    ``clearance`` above it.

    Args:
        grasp: the candidate (map frame).
        support: the supporting surface's height, m, or None.
        clearance: the least height of the closed pads above the support, m.
        width_margin: the margin the synthesis added to each side of the measured width, m.
        depth_bias: how much deeper than the closing centre the pads' centre goes, m.

    Returns:
        A new candidate with the same centre and axes; ``details["center_depth"]`` is the closing
        centre's new depth in front of the palm (the pads' depth, or more where the support is near).
    """
    width = max(grasp.width - 2.0 * width_margin, 0.0)
    depth = pad_center_depth(width) - depth_bias
    old = float(grasp.details.get("center_depth", HSR_HAND.closing_center_z))
    R = grasp.pose[:3, :3]
    center = grasp.center
    if support is not None:
        # the closed pads' corners, relative to the closing centre
        corners = [
            R
            @ np.array([sx * PAD_SIZE_X / 2.0, sy * (width / 2.0 + PAD_THICKNESS), depth_bias + sz * PAD_LENGTH / 2.0])
            for sx in (-1, 1)
            for sy in (-1, 1)
            for sz in (-1, 1)
        ]
        low = center[2] + min(float(c[2]) for c in corners)
        approach_z = float(R[2, 2])
        if low < support + clearance and approach_z < -1e-3:
            # backing the palm off by e along -approach raises the pads by -approach_z * e; at most
            # until the closing centre lies 5 mm inside the pads' far edge
            e = min((support + clearance - low) / -approach_z, depth_bias + PAD_LENGTH / 2.0 - 0.005)
            depth += e
    pose = grasp.pose.copy()
    pose[:3, 3] = center - R[:, 2] * depth
    details = dict(grasp.details)
    details["center_depth"] = depth
    details["planned_center_depth"] = old
    return GraspCandidate(pose, grasp.width, grasp.score, grasp.approach.copy(), grasp.antipodal_quality, details)
