import math

import numpy as np
import pytest

from capermoma_bt.mapping import OccupancyGrid, distance_field, find_frontiers, frontier_mask, next_best_view
from capermoma_bt.mapping.nbv import best_heading, ray_gains
from capermoma_bt.robot.interface import Pose2D


def test_frontier_cells_clusters_and_min_size():
    free = np.zeros((10, 10), bool)
    unknown = np.ones((10, 10), bool)
    free[1:9, 1:9] = True
    unknown[1:9, 1:9] = False
    unknown[4, 4] = True  # a lone unknown cell inside: 8 frontier neighbours
    free[4, 4] = False
    fm = frontier_mask(free, unknown)
    # The ring of the free square's border (28 cells) plus the 8 around the hole.
    assert fm.sum() == 28 + 8
    fr = find_frontiers(free, unknown, 0.1, (0.0, 0.0), min_size=9)
    assert len(fr) == 1 and fr[0].size == 28
    assert fr[0].centroid == pytest.approx([0.5, 0.5])
    fr = find_frontiers(free, unknown, 0.1, (0.0, 0.0), min_size=1)
    assert [f.size for f in fr] == [28, 8]
    assert find_frontiers(free, np.zeros_like(unknown), 0.1, (0, 0)) == []


def test_distance_field_straight_diagonal_and_walls():
    passable = np.ones((20, 20), bool)
    d = distance_field(passable, (0, 0), resolution=0.1)
    assert d[0, 10] == pytest.approx(1.0)
    assert d[10, 10] == pytest.approx(math.sqrt(2) * 1.0)
    wall = passable.copy()
    wall[:15, 5] = False
    d = distance_field(wall, (0, 0), resolution=0.1)
    # Around the wall's end at row 15: down 15, across 1 diagonal-ish, back up.
    assert d[0, 10] > 2.9 and np.isfinite(d[0, 10])
    closed = passable.copy()
    closed[:, 5] = False
    d = distance_field(closed, (0, 0), resolution=0.1)
    assert np.isinf(d[0, 10]) and np.isinf(d[0, 5])
    # No corner cutting between two diagonal obstacles.
    pinch = np.ones((3, 3), bool)
    pinch[0, 1] = pinch[1, 0] = False
    assert distance_field(pinch, (0, 0), 1.0)[1, 1] == np.inf
    # A start inside an obstacle margin snaps to the nearest passable cell.
    start_blocked = passable.copy()
    start_blocked[0, 0] = False
    assert distance_field(start_blocked, (0, 0), 0.1, start_search_m=0.2)[0, 2] == pytest.approx(0.2)


def test_best_heading_window():
    per_ray = np.zeros((1, 8))
    per_ray[0, 7] = per_ray[0, 0] = 1.0  # around angle 0 (wrapping)
    heading, total = best_heading(per_ray, fov=2 * math.pi / 4)
    assert total[0] == 2.0 and heading[0] == pytest.approx(-math.pi / 8)


def corridor_grid():
    """Free known corridor x in [0, 3], y in [-1, 1], walls at y = +-1, unknown beyond x = 3."""
    g = OccupancyGrid(resolution=0.05, bounds=(-1.0, -2.0, 8.0, 2.0), grow=False)
    xy = g.cell_to_world(np.stack(np.mgrid[0 : g.shape[0], 0 : g.shape[1]], axis=-1))
    inside = (xy[..., 0] > 0) & (xy[..., 0] < 3.0) & (np.abs(xy[..., 1]) < 1.0)
    wall = (xy[..., 0] > -0.1) & (np.abs(np.abs(xy[..., 1]) - 1.0) < 0.05)
    g._laser[inside] = -2.0
    g._laser[wall] = 2.0
    back = (xy[..., 0] > -0.1) & (xy[..., 0] < 0.0) & (np.abs(xy[..., 1]) < 1.0)
    g._laser[back] = 2.0
    return g


def test_ray_gain_counts_unknown_area():
    g = corridor_grid()
    gain, interest = ray_gains(
        g.occupied(), g.unknown(), g.resolution, g.origin, np.array([[2.5, 0.0]]), n_rays=72, sensor_range=2.0
    )
    # Rays toward +x see unknown from x = 3 on; rays toward the walls see none.
    toward_x = gain[0, 0]
    # The area of the ray's wedge from r = 0.5 to 2: (2^2 - 0.5^2) / 2 * dtheta.
    assert toward_x == pytest.approx((4 - 0.25) / 2 * 2 * math.pi / 72, rel=0.03)
    assert gain[0, 18] == 0.0 and gain[0, 36] == 0.0
    assert np.all(interest == 0)


def test_next_best_view_faces_the_unknown_end():
    g = corridor_grid()
    res = next_best_view(g, Pose2D(0.5, 0.0, 0.0), np.random.default_rng(0))
    assert res is not None
    assert 1.0 < res.goal.x < 3.0 and abs(res.goal.y) < 0.6  # inside, clear of the inflated walls
    assert abs(res.goal.theta) < math.radians(25)
    assert res.cost == pytest.approx(math.hypot(res.goal.x - 0.525, res.goal.y - 0.025), abs=0.3)
    assert res.utility == pytest.approx(res.gain * math.exp(-0.25 * res.cost))
    assert res.frontier.centroid[0] == pytest.approx(2.975, abs=0.05)
    # Same seed, same goal.
    again = next_best_view(corridor_grid(), Pose2D(0.5, 0.0, 0.0), np.random.default_rng(0))
    assert again.goal == res.goal


def test_no_frontier_or_unreachable_gives_none_with_a_reason():
    g = corridor_grid()
    g._laser[g.unknown()] = 2.0  # everything else known occupied: a closed room
    diag = {}
    assert next_best_view(g, Pose2D(0.5, 0.0, 0.0), np.random.default_rng(0), diagnostics=diag) is None
    assert diag["reason"] == "no frontier left"
    g = corridor_grid()
    xy = g.cell_to_world(np.stack(np.mgrid[0 : g.shape[0], 0 : g.shape[1]], axis=-1))
    g._laser[(xy[..., 0] > 1.0) & (xy[..., 0] < 1.1)] = 2.0  # a wall across the corridor
    diag = {}
    assert next_best_view(g, Pose2D(0.5, 0.0, 0.0), np.random.default_rng(0), diagnostics=diag) is None
    assert "no reachable" in diag["reason"]


def test_path_cost_and_interest_change_the_choice():
    # Two frontiers: a small opening near the robot and a large one far away.
    g = OccupancyGrid(resolution=0.05, bounds=(-1.0, -1.0, 11.0, 3.0), grow=False)
    xy = g.cell_to_world(np.stack(np.mgrid[0 : g.shape[0], 0 : g.shape[1]], axis=-1))
    g._laser[:] = 2.0
    hall = (xy[..., 0] > 0) & (xy[..., 0] < 8.0) & (xy[..., 1] > 0) & (xy[..., 1] < 1.2)
    g._laser[hall] = -2.0
    g._laser[(xy[..., 0] >= 8.0) & (xy[..., 1] > 0) & (xy[..., 1] < 1.2)] = 0.0  # wide open end, far
    side = (xy[..., 0] > 1.2) & (xy[..., 0] < 1.6) & (xy[..., 1] >= 1.2) & (xy[..., 1] < 2.0)
    g._laser[side] = 0.0  # a niche, near
    robot = Pose2D(0.7, 0.6, 0.0)
    near = next_best_view(g, robot, np.random.default_rng(1), lam=2.0)
    far = next_best_view(g, robot, np.random.default_rng(1), lam=0.0)
    assert near.goal.x < 3.0 and far.goal.x > 6.0
    # Object-targeted gain: interest on a surface by the niche pulls a lambda-0 choice back.
    interest = np.zeros(g.shape)
    interest[(xy[..., 0] > 3.0) & (xy[..., 0] < 3.4) & (xy[..., 1] > -0.05) & (xy[..., 1] < 0.0)] = 1.0
    pulled = next_best_view(g, robot, np.random.default_rng(1), lam=0.0, interest=interest, interest_weight=50.0)
    assert pulled.goal.x < 6.0
