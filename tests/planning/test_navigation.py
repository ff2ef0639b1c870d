"""plan_path on grids, grid_distance, and PathFollower in a kinematic simulation (dt 0.1 s)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import ndimage

from capermoma_bt.planning.navigation import PlanFailure, grid_distance, plan_path, plan_path_result
from capermoma_bt.planning.path2d import Path2D
from capermoma_bt.planning.path_follower import FollowerConfig, PathFollower
from capermoma_bt.robot.interface import Pose2D

RES = 0.05
ORIGIN = (-1.0, -2.0)


def _world() -> tuple[np.ndarray, np.ndarray]:
    """A 6 x 5 m room with a wall from the bottom (gap at the top); obstacles and the grid inflated by 0.4 m."""
    obstacles = np.zeros((100, 120), dtype=bool)  # y: -2..3, x: -1..5
    obstacles[:, :2] = obstacles[:, -2:] = obstacles[:2, :] = obstacles[-2:, :] = True
    obstacles[0:65, 58:62] = True  # wall at x 1.9..2.1, from y -2 up to 1.25
    radius = int(round(0.4 / RES))
    yy, xx = np.mgrid[-radius : radius + 1, -radius : radius + 1]
    inflated = ndimage.binary_dilation(obstacles, structure=(xx**2 + yy**2) <= radius**2)
    return obstacles, inflated


def _blocked_at(grid: np.ndarray, xy: np.ndarray) -> bool:
    ix = int(math.floor((xy[0] - ORIGIN[0]) / RES))
    iy = int(math.floor((xy[1] - ORIGIN[1]) / RES))
    return bool(grid[iy, ix])


def _simulate(follower: PathFollower, pose: Pose2D, dt: float = 0.1, t_max: float = 120.0):
    """Kinematic integration of base-frame commands; checks the limits at every step."""
    cfg = follower.config
    v = np.zeros(3)
    t, poses = 0.0, [pose]
    while not follower.done(pose):
        assert t < t_max, "follower did not finish"
        cmd = np.array(follower.step(pose, v, dt))
        assert math.hypot(cmd[0], cmd[1]) <= cfg.max_vel_xy + 1e-9
        assert abs(cmd[2]) <= cfg.max_vel_theta + 1e-9
        assert math.hypot(*(cmd[:2] - v[:2])) / dt <= cfg.max_acc_xy + 1e-6
        assert abs(cmd[2] - v[2]) / dt <= cfg.max_acc_theta + 1e-6
        c, s = math.cos(pose.theta), math.sin(pose.theta)
        pose = Pose2D(
            pose.x + (c * cmd[0] - s * cmd[1]) * dt, pose.y + (s * cmd[0] + c * cmd[1]) * dt, pose.theta + cmd[2] * dt
        )
        v, t = cmd, t + dt
        poses.append(pose)
    return t, poses


def test_path_goes_around_the_wall_and_is_free() -> None:
    _, blocked = _world()
    result = plan_path_result(blocked, RES, ORIGIN, (0.5, -1.0), (3.5, -1.0), seed=3)
    assert result.ok and result.failure is None
    path = result.path
    assert path.start == pytest.approx([0.5, -1.0]) and path.goal == pytest.approx([3.5, -1.0])
    for p in path.sample(RES * 0.25):
        assert not _blocked_at(blocked, p)
    # around the wall's end (inflated to y 1.65): up and down again, near the shortest way
    assert max(path.points[:, 1]) > 1.6
    shortest = 2 * math.hypot(1.5 - 0.4, 1.65 + 1.0) + 0.8
    assert shortest * 0.98 < path.length() < shortest * 1.15


def test_same_seed_same_path() -> None:
    _, blocked = _world()
    a = plan_path(blocked, RES, ORIGIN, (0.5, -1.0), (3.5, -1.0), seed=7)
    b = plan_path(blocked, RES, ORIGIN, (0.5, -1.0), (3.5, -1.0), seed=7)
    assert a is not None and b is not None
    assert np.array_equal(a.points, b.points)


def test_straight_line_when_free() -> None:
    _, blocked = _world()
    path = plan_path(blocked, RES, ORIGIN, (0.0, 2.0), (4.0, 2.2))
    assert path is not None and len(path.points) == 2


def test_failure_reasons() -> None:
    obstacles, blocked = _world()
    assert plan_path_result(blocked, RES, ORIGIN, (0.5, -1.0), (2.0, -1.0)).failure is PlanFailure.GOAL_BLOCKED
    assert plan_path_result(blocked, RES, ORIGIN, (0.5, -1.0), (9.0, 0.0)).failure is PlanFailure.GOAL_BLOCKED
    # in the wall's middle: the nearest free cell is 0.5 m away
    assert (
        plan_path_result(blocked, RES, ORIGIN, (2.0, -1.0), (0.5, -1.0), escape_radius=0.3).failure
        is PlanFailure.START_BLOCKED
    )
    assert plan_path_result(blocked, RES, ORIGIN, (2.0, -1.0), (0.5, -1.0), escape_radius=0.6).ok
    closed = blocked.copy()
    closed[:, 55:65] = True  # the wall now reaches the top
    result = plan_path_result(closed, RES, ORIGIN, (0.5, -1.0), (3.5, -1.0), time_limit=5.0)
    assert result.failure is PlanFailure.NO_PATH
    assert plan_path(closed, RES, ORIGIN, (0.5, -1.0), (3.5, -1.0)) is None


def test_start_inside_inflation_escapes() -> None:
    obstacles, blocked = _world()
    start = (1.65, -1.0)  # 0.25 m from the wall: inside the 0.4 m inflation, not in the wall
    assert _blocked_at(blocked, np.array(start)) and not _blocked_at(obstacles, np.array(start))
    result = plan_path_result(blocked, RES, ORIGIN, start, (0.0, 0.0))
    assert result.ok
    assert result.path.start == pytest.approx(start)
    assert 0.1 < result.path.escape_length < 0.25
    assert not _blocked_at(blocked, np.array(result.start_used_xy))
    for p in result.path.sample(RES * 0.25):
        assert not _blocked_at(obstacles, p)


def test_grid_distance() -> None:
    _, blocked = _world()
    dist = grid_distance(blocked, RES, ORIGIN, (0.5, -1.0))
    assert dist[blocked].max() == math.inf
    # same cell: 0; 0.8 m to the right on free ground: 0.8 m (straight cells)
    assert dist[20, 30] == pytest.approx(0.0)
    assert dist[20, 46] == pytest.approx(0.8)
    # behind the wall: longer than the straight distance, close to the path planner's length
    behind = dist[20, 90]
    path = plan_path(blocked, RES, ORIGIN, (0.5, -1.0), (3.5, -1.0))
    assert behind > 3.0
    assert behind == pytest.approx(path.length(), rel=0.12)
    assert np.isinf(grid_distance(blocked, RES, ORIGIN, (2.0, -1.0))).all()  # start blocked


@pytest.mark.parametrize("final_heading, face_point", [(0.0, None), (None, (2.0, 2.5)), (math.pi / 2, None)])
def test_follower_reaches_goal_around_obstacle(final_heading, face_point) -> None:
    obstacles, blocked = _world()
    path = plan_path(blocked, RES, ORIGIN, (0.5, -1.0), (3.5, -1.0), seed=1)
    follower = PathFollower(path, final_heading=final_heading, face_point=face_point)
    t, poses = _simulate(follower, Pose2D(0.5, -1.0, -math.pi / 2))
    end = poses[-1]
    assert math.hypot(end.x - 3.5, end.y + 1.0) <= follower.config.pos_tol
    assert t >= path.length() / 0.3
    assert t < path.length() / 0.3 + 15.0
    for pose in poses:
        assert not _blocked_at(obstacles, np.array([pose.x, pose.y]))
        s = path.project(np.array([pose.x, pose.y]))
        assert np.linalg.norm(path.point_at(s) - [pose.x, pose.y]) < 0.05
    if face_point is not None:
        # the target stays in view (within 0.3 rad of straight ahead) once the first turn is made
        for pose in poses[20:]:
            bearing = math.atan2(face_point[1] - pose.y, face_point[0] - pose.x)
            assert abs((bearing - pose.theta + math.pi) % (2 * math.pi) - math.pi) < 0.3
    if final_heading is not None:
        assert abs((end.theta - final_heading + math.pi) % (2 * math.pi) - math.pi) <= follower.config.heading_tol


def test_blocked_ahead_detects_a_new_obstacle() -> None:
    _, blocked = _world()
    path = Path2D(np.array([[0.0, 2.0], [4.0, 2.0]]))
    follower = PathFollower(path)
    assert not follower.blocked_ahead(blocked, RES, ORIGIN, horizon=1.5)
    changed = blocked.copy()
    changed[78:82, 38:42] = True  # a box at x 0.9-1.1, y 1.9-2.1
    assert follower.blocked_ahead(changed, RES, ORIGIN, horizon=1.5)
    assert not follower.blocked_ahead(changed, RES, ORIGIN, horizon=0.8)


def test_config_limits_default_to_hsr() -> None:
    cfg = FollowerConfig()
    assert (cfg.max_vel_xy, cfg.max_vel_theta, cfg.max_acc_xy, cfg.max_acc_theta) == (0.3, 1.5, 3.0, 15.0)


def test_the_wall_clock_guard_ends_the_run_instead_of_handing_out_another_plan(monkeypatch) -> None:
    """A plan cut off by wall time would depend on the machine's load: the guard raises instead."""
    from capermoma_bt.errors import WallClockGuard
    from capermoma_bt.planning import work_budget

    _, blocked = _world()
    normal = plan_path_result(blocked, RES, ORIGIN, (0.5, -1.0), (3.5, -1.0), seed=3)
    assert normal.ok
    monkeypatch.setattr(work_budget, "WALL_CAP_FACTOR", 0.0)  # a machine starved beyond the guard
    monkeypatch.setattr(work_budget, "WALL_CAP_MIN_S", 0.0)
    with pytest.raises(WallClockGuard, match=r"base path planning ran past 0 s of wall time \(its budget: 0.2 s\)"):
        plan_path_result(blocked, RES, ORIGIN, (0.5, -1.0), (3.5, -1.0), seed=3)
    assert not issubclass(WallClockGuard, Exception)  # no skill's `except Exception` turns it into a FAILURE
