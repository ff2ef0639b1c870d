"""solve_head: the target on the optical axis, within 1 px, limits respected."""

from __future__ import annotations

import math

import numpy as np
import pytest

from capermoma_bt.planning.head import (
    DEFAULT_INTRINSICS,
    PAN_LIMITS,
    TILT_LIMITS,
    camera_pose,
    head_tracking_step,
    pixel_error,
    project,
    solve_head,
)
from capermoma_bt.planning.kinematics import HsrKinematics
from capermoma_bt.robot.interface import Pose2D


def _random_target(rng: np.random.Generator) -> tuple[np.ndarray, Pose2D, float]:
    """A target in front or to the sides (within the pan range), 0.8-4 m away, at table-ish heights."""
    base = Pose2D(float(rng.uniform(-3, 3)), float(rng.uniform(-3, 3)), float(rng.uniform(-math.pi, math.pi)))
    lift = float(rng.uniform(0.0, 0.69))
    bearing, dist, height = rng.uniform(-2.5, 1.5), rng.uniform(0.8, 4.0), rng.uniform(0.0, 1.3)
    local = np.array([dist * math.cos(bearing), dist * math.sin(bearing), height, 1.0])
    return (base.matrix() @ local)[:3], base, lift


def test_random_targets_project_within_one_pixel(kin: HsrKinematics) -> None:
    rng = np.random.default_rng(11)
    worst = 0.0
    for _ in range(300):
        target, base, lift = _random_target(rng)
        pan, tilt = solve_head(target, base, lift, kin=kin)
        assert PAN_LIMITS[0] <= pan <= PAN_LIMITS[1] and TILT_LIMITS[0] <= tilt <= TILT_LIMITS[1]
        du, dv = pixel_error(target, base, lift, pan, tilt, kin=kin)
        worst = max(worst, abs(du), abs(dv))
        u, v, depth = project(target, camera_pose(kin, base, lift, pan, tilt))
        assert depth > 0.0
        assert (u, v) == pytest.approx((DEFAULT_INTRINSICS.cx + du, DEFAULT_INTRINSICS.cy + dv))
    assert worst < 1.0


def test_camera_offset_matters_at_close_range(kin: HsrKinematics) -> None:
    # aiming the pan/tilt axes (ignoring the camera offset) misses a near target by many pixels
    base = Pose2D(0.0, 0.0, 0.0)
    target = np.array([0.7, 0.3, 0.4])
    naive_pan = math.atan2(target[1], target[0])
    pan, tilt = solve_head(target, base, 0.0, kin=kin)
    du_naive, _ = pixel_error(target, base, 0.0, naive_pan, tilt, kin=kin)
    assert abs(du_naive) > 10.0
    du, dv = pixel_error(target, base, 0.0, pan, tilt, kin=kin)
    assert max(abs(du), abs(dv)) < 1.0


def test_target_above_reach_clamps_tilt(kin: HsrKinematics) -> None:
    base = Pose2D(0.0, 0.0, 0.0)
    pan, tilt = solve_head([0.5, 0.0, 3.0], base, 0.0, kin=kin)
    assert tilt == pytest.approx(TILT_LIMITS[1])
    assert abs(pixel_error([0.5, 0.0, 3.0], base, 0.0, pan, tilt, kin=kin)[1]) > 50.0


def test_pan_branch_follows_current(kin: HsrKinematics) -> None:
    # straight behind: pan pi is out of range (upper 1.75), -pi is inside
    base = Pose2D(0.0, 0.0, 0.0)
    pan, _ = solve_head([-2.0, -0.02, 1.0], base, 0.0, current=(-3.0, 0.0), kin=kin)
    assert pan == pytest.approx(-math.pi, abs=0.05)
    assert PAN_LIMITS[0] <= pan


def test_blind_sector_clamps_to_nearest_limit(kin: HsrKinematics) -> None:
    base = Pose2D(0.0, 0.0, 0.0)
    # bearing 2.0 rad: between the upper limit 1.75 and -3.84 + 2 pi = 2.44; nearer 1.75
    pan, _ = solve_head([2.0 * math.cos(2.0), 2.0 * math.sin(2.0), 1.0], base, 0.0, kin=kin)
    assert pan == pytest.approx(PAN_LIMITS[1])


def test_head_tracking_step_limits_speed() -> None:
    assert head_tracking_step((0.0, 0.0), (1.0, -0.05), 0.1) == pytest.approx((0.1, -0.05))
    assert head_tracking_step((0.0, 0.0), (-1.0, 1.0), 0.1, vel_limit=0.5) == pytest.approx((-0.05, 0.05))
    # a desired value beyond the limits is clamped
    assert head_tracking_step((1.7, 0.5), (3.0, 2.0), 1.0) == pytest.approx((PAN_LIMITS[1], TILT_LIMITS[1]))
