from __future__ import annotations

import pytest

from capermoma_bt.errors import UserError
from capermoma_bt.grasping.scoring import AntipodalScorer, GraspScorer, available_scorers, load_scorer

BASE = {
    "antipodal_quality": 1.0,
    "antipodal_cos": 1.0,
    "num_points": 40.0,
    "width": 0.05,
    "max_opening": 0.135,
    "depth_error": 0.0,
    "finger_depth": 0.05,
    "approach_z": -1.0,
    "lateral_offset": 0.0,
}


def test_antipodal_scorer_prefers_top_then_side_then_below():
    s = AntipodalScorer()
    top = s.score(BASE)
    side = s.score({**BASE, "approach_z": 0.0})
    below = s.score({**BASE, "approach_z": 1.0})
    assert top > side > below
    assert s.approach_preference(-1.0) == pytest.approx(1.0)
    assert s.approach_preference(0.0) == pytest.approx(0.8)
    assert s.approach_preference(1.0) == pytest.approx(-1.0)


def test_antipodal_scorer_terms():
    s = AntipodalScorer()
    assert s.score(BASE) == pytest.approx(0.45 + 0.15 + 0.15 + 0.05 * (1 - 0.05 / 0.135) + 0.20)
    assert s.score({**BASE, "antipodal_quality": 0.5}) == pytest.approx(s.score(BASE) - 0.225)
    assert s.score({**BASE, "depth_error": 0.025}) == pytest.approx(s.score(BASE) - 0.15)
    assert s.score({**BASE, "num_points": 15.0}) == pytest.approx(s.score(BASE) - 0.075)


def test_load_scorer():
    assert isinstance(load_scorer("antipodal"), AntipodalScorer)
    assert "antipodal" in available_scorers()
    with pytest.raises(UserError, match="unknown grasp scorer 'nope'"):
        load_scorer("nope")
    with pytest.raises(NotImplementedError):
        GraspScorer().score(BASE)
