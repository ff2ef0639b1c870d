"""Grasp scorers: the analytic antipodal scorer, and the plug-in point for others.

A scorer turns the geometric features of one grasp candidate (a flat ``Mapping[str, float]``,
the keys listed in :data:`FEATURE_NAMES`) into a number, higher is better. Third parties add
scorers through the entry-point group ``capermoma_bt.grasp_scorers`` (a learned CNN scorer, as
GPD has, would be one); :func:`load_scorer` finds them by name.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from importlib import metadata

import numpy as np

from capermoma_bt.errors import UserError

#: The entry-point group scorers register under.
ENTRY_POINT_GROUP = "capermoma_bt.grasp_scorers"

#: Features every candidate carries (see :mod:`capermoma_bt.grasping.candidates`).
FEATURE_NAMES = (
    "antipodal_quality",  # 0..1: share of contacts inside the friction cone, both fingers
    "antipodal_cos",  # mean cosine between contact normals and the closing axis (signed)
    "num_points",  # object points inside the closing region
    "width",  # opening the object needs (m)
    "max_opening",  # the hand's largest opening (m)
    "depth_error",  # |contact depth - pad centre| along the approach (m)
    "finger_depth",  # the pads' length along the approach (m)
    "approach_z",  # z component of the approach direction in the map frame (-1: from above)
    "lateral_offset",  # |shift of the contacts' midpoint from the closing centre| (m)
)


class GraspScorer:
    """Base class of grasp scorers. Subclasses implement :meth:`score`."""

    #: The name a scorer is known by (entry-point name).
    name: str = "base"

    def score(self, candidate_features: Mapping[str, float]) -> float:
        """Score one candidate from its features; higher is better."""
        raise NotImplementedError

    def score_many(self, features: list[Mapping[str, float]]) -> np.ndarray:
        """Score a batch; override for a vectorised scorer."""
        return np.array([self.score(f) for f in features], dtype=float)


@dataclass(frozen=True)
class AntipodalScorer(GraspScorer):
    """An analytic score in [0, ~1] from antipodality, support, centring and the approach.

    ``score = w_antipodal * antipodal_quality + w_support * min(1, num_points / support_points)
    + w_centre * (1 - depth_error / (finger_depth / 2)) + w_width * (1 - width / max_opening)
    + w_approach * approach_preference``, clipped terms in [0, 1].

    The approach preference favours grasps from above (``approach_z = -1``: 1.0) and from the
    side (``approach_z = 0``: ``side_preference``), and punishes approaches from below, where
    the hand would have to pass through the table (``approach_z > 0``: linearly down to -1).
    """

    w_antipodal: float = 0.45
    w_support: float = 0.15
    w_centre: float = 0.15
    w_width: float = 0.05
    w_approach: float = 0.20
    support_points: float = 30.0
    side_preference: float = 0.8
    name: str = "antipodal"

    def approach_preference(self, approach_z: float) -> float:
        """1 from above, ``side_preference`` from the side, down to -1 from straight below."""
        az = float(approach_z)
        if az <= 0.0:
            # between side (0) and top (-1): blend
            return self.side_preference + (1.0 - self.side_preference) * (-az)
        return self.side_preference - (1.0 + self.side_preference) * az

    def score(self, candidate_features: Mapping[str, float]) -> float:
        f = candidate_features
        support = min(1.0, float(f["num_points"]) / self.support_points)
        half_depth = 0.5 * max(float(f["finger_depth"]), 1e-6)
        centre = float(np.clip(1.0 - float(f["depth_error"]) / half_depth, 0.0, 1.0))
        width = float(np.clip(1.0 - float(f["width"]) / max(float(f["max_opening"]), 1e-6), 0.0, 1.0))
        return (
            self.w_antipodal * float(f["antipodal_quality"])
            + self.w_support * support
            + self.w_centre * centre
            + self.w_width * width
            + self.w_approach * self.approach_preference(float(f["approach_z"]))
        )


def available_scorers() -> dict[str, str]:
    """Scorer names -> "module:attr", the built-in one plus those installed as entry points."""
    found = {"antipodal": f"{__name__}:AntipodalScorer"}
    for ep in metadata.entry_points(group=ENTRY_POINT_GROUP):
        found[ep.name] = ep.value
    return found


def load_scorer(name: str) -> GraspScorer:
    """An instance of the scorer called ``name`` (built-in ``antipodal`` or an entry point).

    Raises:
        UserError: No scorer of that name, or it is not a :class:`GraspScorer`.
    """
    if name == "antipodal":
        return AntipodalScorer()
    for ep in metadata.entry_points(group=ENTRY_POINT_GROUP):
        if ep.name == name:
            obj = ep.load()
            scorer = obj() if isinstance(obj, type) else obj
            if not isinstance(scorer, GraspScorer):
                raise UserError(
                    f"grasp scorer {name!r} ({ep.value}) is not a GraspScorer; "
                    "subclass capermoma_bt.grasping.scoring.GraspScorer"
                )
            return scorer
    known = ", ".join(sorted(available_scorers()))
    raise UserError(f"unknown grasp scorer {name!r}; installed: {known}")
