"""Place spots over a whole region, the free ones, and the first stop near a region against a wall."""

from __future__ import annotations

import math

import numpy as np
import pytest

from capermoma_bt.reachability.place_spots import MAX_SPOTS, free_spots, region_spots, stop_near


def _local(spots, center, yaw):
    c, s = math.cos(yaw), math.sin(yaw)
    d = spots - np.asarray(center)
    return np.column_stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]])


def test_spots_cover_the_region_centre_first_and_respect_yaw_and_margin():
    spots = region_spots((2.0, 1.0), (0.3, 0.2), 0.6, margin=0.03)
    assert np.allclose(spots[0], (2.0, 1.0))
    d = np.hypot(*(spots - (2.0, 1.0)).T)
    assert np.all(np.diff(d) >= -1e-9)  # by distance from the centre
    local = _local(spots, (2.0, 1.0), 0.6)
    assert np.all(np.abs(local[:, 0]) <= 0.12 + 1e-9) and np.all(np.abs(local[:, 1]) <= 0.07 + 1e-9)
    assert len(spots) == 15  # 5 x 3 at 5 cm
    assert np.abs(local[:, 0]).max() == pytest.approx(0.10)


def test_a_large_region_is_covered_to_its_ends_by_a_coarser_grid():
    spots = region_spots((0.0, 0.0), (2.0, 0.3), 0.0, margin=0.03)
    assert len(spots) <= MAX_SPOTS
    assert spots[:, 0].min() < -0.7 and spots[:, 0].max() > 0.7


def test_a_region_smaller_than_the_margin_gives_its_centre():
    assert np.allclose(region_spots((1.0, 2.0), (0.04, 0.04), 0.0, margin=0.03), [[1.0, 2.0]])


def test_free_spots_drop_those_with_something_standing_on_them():
    spots = np.array([[0.0, 0.0], [0.2, 0.0], [0.4, 0.0]])
    surface = 0.5
    points = np.array(
        [
            [0.0, 0.0, 0.505],  # the surface itself (noise): not an obstacle
            [0.21, 0.01, 0.56],  # an object on the second spot
            [0.4, 0.0, 1.2],
        ]
    )  # far above (the robot's arm): ignored
    assert free_spots(spots, points, surface, radius=0.05).tolist() == [True, False, True]
    assert free_spots(spots, None, surface, radius=0.05).all()


def test_the_first_stop_goes_around_a_region_against_a_wall():
    res, origin = 0.05, (0.0, 0.0)
    passable = np.ones((80, 80), bool)  # 4 x 4 m
    passable[:, 60:] = False  # a wall and what lies behind it from x = 3 m on
    passable[30:50, 36:60] = False  # a cabinet beside the region, towards the robot
    center = (2.8, 2.0)  # the region, against the wall
    robot = (3.5 - 3.0, 2.0)  # the robot straight in front of it
    stop = stop_near(center, robot, passable, res, origin, distance=0.9)
    assert stop is not None
    r, c = int(stop[1] / res), int(stop[0] / res)
    assert passable[r, c]
    assert math.dist(stop[:2], center) == pytest.approx(0.9)
    # it faces the region
    assert math.atan2(center[1] - stop[1], center[0] - stop[0]) == pytest.approx(stop[2])
    # the straight line's point (1.9, 2.0) lies in the cabinet: the stop is elsewhere
    assert not passable[int(2.0 / res), int(1.9 / res)]
    closed = np.zeros_like(passable)
    assert stop_near(center, robot, closed, res, origin, distance=0.9) is None
