"""Base placement from the inverse reachability map: filters, reasons, and an IK check."""

from __future__ import annotations

import numpy as np
import pytest

from capermoma_bt.reachability.placement import (
    REASON_COLLISION,
    REASON_DISTANCE,
    REASON_NO_GRASPS,
    REASON_UNREACHABLE,
    PlacementChoice,
    footprint_free,
    place_base,
)
from capermoma_bt.robot.hsrb_model import BASE_RADIUS
from capermoma_bt.robot.interface import Pose2D

from .ik_check import ArmIK
from .placement_scene import ORIGIN, RESOLUTION, TABLE, TABLE_Z, grasp, room_grid, synthetic_grasps

ROBOT = (-2.0, 0.5)


def _place(rmap, grasps, target=(0.8, 0.1, TABLE_Z + 0.04), **kw):
    return place_base(grasps, rmap, room_grid(), RESOLUTION, ORIGIN, ROBOT, target_xyz=target, **kw)


def _clearance_to_table(x, y):
    x0, x1, y0, y1 = TABLE
    dx = max(x0 - x, 0.0, x - x1)
    dy = max(y0 - y, 0.0, y - y1)
    return float(np.hypot(dx, dy))


def test_footprint_free_exact():
    blocked = np.zeros((10, 10), dtype=bool)
    blocked[5, 5] = True  # the cell x in [0.5, 0.6), y in [0.5, 0.6)
    xy = np.array([[0.55, 0.55], [0.55, 0.75], [0.55, 0.85], [0.05, 0.05], [-0.5, 0.5]])
    # the blocked cell's nearest point is 0.15 m from (0.55, 0.75), 0.25 m from (0.55, 0.85)
    free = footprint_free(xy, blocked, 0.1, (0.0, 0.0), footprint_radius=0.26, outside_is_blocked=False)
    np.testing.assert_array_equal(free, [False, False, False, True, True])
    free = footprint_free(xy, blocked, 0.1, (0.0, 0.0), footprint_radius=0.24, outside_is_blocked=False)
    np.testing.assert_array_equal(free, [False, False, True, True, True])
    # with the default, a disk that leaves the grid counts as blocked
    edge = footprint_free(xy, blocked, 0.1, (0.0, 0.0), footprint_radius=0.26)
    np.testing.assert_array_equal(edge, [False, False, False, False, False])
    inflated = footprint_free(xy, blocked, 0.1, (0.0, 0.0), footprint_radius=None, outside_is_blocked=False)
    np.testing.assert_array_equal(inflated, [False, True, True, True, True])


@pytest.mark.parametrize("obj_xy", [(0.8, 0.1), (0.65, -0.2), (1.0, 0.25)])
def test_best_placement_is_clear_and_reaches_the_grasp(shipped_map, obj_xy):
    grasps = synthetic_grasps(obj_xy)
    res = _place(shipped_map, grasps, target=(*obj_xy, TABLE_Z + 0.04))
    assert res.reason is None and res.best is res.ranked[0]
    base, g, score = res.best
    assert isinstance(res.best, PlacementChoice) and isinstance(base, Pose2D)
    assert score == max(c.score for c in res.ranked)
    ik = ArmIK()
    ok = 0
    for choice in res.ranked[:10]:
        b = choice.base
        assert _clearance_to_table(b.x, b.y) >= BASE_RADIUS + 0.03 - 1e-9
        d = np.hypot(b.x - obj_xy[0], b.y - obj_xy[1])
        assert 0.25 <= d <= 1.0
        dp, ang = ik.solve(b, choice.arm_seed, choice.grasp.pose)
        ok += dp < 0.03 and ang < 10.0
    assert ok >= 8


def test_ik_reaches_most_grasps_over_many_targets(shipped_map):
    ik = ArmIK()
    rng = np.random.default_rng(5)
    reached = total = 0
    for _ in range(12):
        obj_xy = (rng.uniform(0.65, 1.35), rng.uniform(-0.25, 0.25))
        h = TABLE_Z + rng.uniform(0.02, 0.15)
        res = _place(shipped_map, synthetic_grasps(obj_xy, h), target=(*obj_xy, h), max_dist=1.2)
        if res.best is None:
            continue
        total += 1
        dp, ang = ik.solve(res.best.base, res.best.arm_seed, res.best.grasp.pose)
        reached += dp < 0.03 and ang < 10.0
    assert total >= 10
    assert reached >= 0.8 * total


def test_reasons(shipped_map):
    assert _place(shipped_map, []).reason == REASON_NO_GRASPS
    high = [grasp((0.8, 0.1, 3.0), (0, 0, -1), (1, 0, 0))]
    assert _place(shipped_map, high, target=(0.8, 0.1, 3.0)).reason == REASON_UNREACHABLE
    assert _place(shipped_map, synthetic_grasps(), min_dist=5.0, max_dist=6.0).reason == REASON_DISTANCE
    full = np.ones((200, 200), dtype=bool)
    res = place_base(synthetic_grasps(), shipped_map, full, RESOLUTION, ORIGIN, ROBOT, target_xyz=(0.8, 0.1, TABLE_Z))
    assert res.reason == REASON_COLLISION and res.best is None and res.ranked == []


def test_path_cost_pulls_toward_the_robot(shipped_map):
    near_left = _place(
        shipped_map,
        synthetic_grasps(),
        weights=__import__("capermoma_bt.reachability.placement", fromlist=["PlacementWeights"]).PlacementWeights(
            path=5.0
        ),
    )
    b = near_left.best.base
    # with a heavy path cost the base ends up on the table's side that faces the robot (x < 0.6)
    assert b.x < TABLE[0]


def test_distance_field_blocks_unreachable_cells(shipped_map):
    field = np.full((200, 200), np.inf)
    res = _place(shipped_map, synthetic_grasps(), distance_field=field)
    assert res.reason == REASON_COLLISION
    field[:, :] = 1.0
    assert _place(shipped_map, synthetic_grasps(), distance_field=field).best is not None
