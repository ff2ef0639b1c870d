"""The odometry drift model and the scan matcher on synthetic rooms (no simulator)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from capermoma_bt.localisation import (
    MatchSettings,
    MotionGate,
    ScanLocaliser,
    WheelOdometry,
    compose,
    match_scan,
    relative,
)
from capermoma_bt.localisation.odometry import OdometryNoise
from capermoma_bt.localisation.scan_matching import scan_points
from capermoma_bt.robot.interface import LaserScan

#: a 6 x 4 m room with a 1 x 0.5 m cupboard and a pillar: walls as segments (x0, y0, x1, y1)
ROOM = np.array(
    [
        [0, 0, 6, 0],
        [6, 0, 6, 4],
        [6, 4, 0, 4],
        [0, 4, 0, 0],
        [4, 3, 5, 3],
        [5, 3, 5, 3.5],
        [5, 3.5, 4, 3.5],
        [4, 3.5, 4, 3],
        [1.0, 1.0, 1.3, 1.0],
        [1.3, 1.0, 1.3, 1.3],
        [1.3, 1.3, 1.0, 1.3],
        [1.0, 1.3, 1.0, 1.0],
    ],
    float,
)
ANGLES = np.linspace(-math.radians(135), math.radians(135), 541)
LASER = np.array([0.1675, 0.0, 0.0])


def cast(base: np.ndarray, walls: np.ndarray = ROOM, range_max: float = 10.0) -> LaserScan:
    """A noise-free scan of the base laser at base pose ``base`` among ``walls``."""
    laser = compose(base, LASER)
    a = ANGLES + laser[2]
    d = np.stack([np.cos(a), np.sin(a)], axis=1)  # (B, 2)
    p0, e = walls[:, :2], walls[:, 2:] - walls[:, :2]  # (W, 2)
    o = laser[:2]
    # solve o + t d = p0 + u e for every ray and wall
    den = d[:, None, 0] * e[None, :, 1] - d[:, None, 1] * e[None, :, 0]
    w = p0[None] - o
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (w[..., 0] * e[None, :, 1] - w[..., 1] * e[None, :, 0]) / den
        u = (w[..., 0] * d[:, None, 1] - w[..., 1] * d[:, None, 0]) / den
    t = np.where((np.abs(den) > 1e-12) & (t > 0) & (u >= 0) & (u <= 1), t, np.inf)
    ranges = t.min(axis=1)
    ranges[ranges >= range_max] = np.inf
    return LaserScan(0.0, float(ANGLES[0]), float(ANGLES[1] - ANGLES[0]), ranges, range_max, np.eye(4))


def test_drift_is_seeded_and_grows_with_distance():
    def drive(seed: int, metres: float) -> np.ndarray:
        odo = WheelOdometry(np.zeros(3), np.random.default_rng(seed))
        true = np.zeros(3)
        step = np.array([0.3 / 240.0, 0.0, 0.0])
        for _ in range(int(metres / step[0])):
            nxt = compose(true, step)
            odo.update(true, nxt)
            true = nxt
        assert odo.distance == pytest.approx(metres, rel=1e-3)
        return relative(true, odo.pose)

    assert np.array_equal(drive(3, 1.0), drive(3, 1.0))
    assert not np.array_equal(drive(3, 1.0), drive(4, 1.0))
    short = [np.hypot(*drive(s, 0.5)[:2]) for s in range(12)]
    long = [np.hypot(*drive(s, 5.0)[:2]) for s in range(12)]
    assert np.median(long) > 3.0 * np.median(short)
    assert 0.005 < np.median(long) < 0.5  # percent-level drift, not zero, not absurd


def test_drift_scale_independent_of_step_size():
    noise = OdometryNoise(trans_scale_sigma=0.0, rot_scale_sigma=0.0)
    errors = {}
    for steps in (10, 1000):
        finals = []
        for seed in range(200):
            odo = WheelOdometry(np.zeros(3), np.random.default_rng(seed), noise)
            for k in range(steps):
                odo.update(np.array([k / steps, 0, 0]), np.array([(k + 1) / steps, 0, 0]))
            finals.append(odo.pose[1])
        errors[steps] = np.std(finals)
    assert errors[10] == pytest.approx(errors[1000], rel=0.3)
    assert errors[10] == pytest.approx(noise.trans_noise, rel=0.3)  # 1 m travelled: sigma = trans_noise


def test_no_motion_no_drift():
    odo = WheelOdometry(np.array([1.0, 2.0, 0.5]), np.random.default_rng(0))
    for _ in range(100):
        odo.update(np.array([1.0, 2.0, 0.5]), np.array([1.0, 2.0, 0.5]))
    assert np.array_equal(odo.pose, [1.0, 2.0, 0.5])


def _map_of(poses) -> ScanLocaliser:
    loc = ScanLocaliser(poses[0])
    for pose in poses:
        loc._add_to_map(cast(pose), pose, LASER)
    return loc


def test_match_recovers_a_known_offset():
    truth = np.array([2.5, 2.0, 0.3])
    loc = _map_of([np.array([2.0, 2.0, 0.0]), np.array([3.0, 1.5, 1.5])])
    points = scan_points(cast(truth).ranges, ANGLES, 10.0, LASER)
    guess = compose(truth, np.array([0.06, -0.04, 0.04]))  # 7 cm and 2.3 degrees off
    result = match_scan(points, guess, loc.map_points())
    assert result.accepted, result.reason
    err = relative(truth, result.pose)
    assert math.hypot(err[0], err[1]) < 0.01
    assert abs(err[2]) < math.radians(0.5)


def test_bad_matches_fall_back_to_the_guess():
    truth = np.array([2.5, 2.0, 0.3])
    loc = _map_of([np.array([2.0, 2.0, 0.0])])
    points = scan_points(cast(truth).ranges, ANGLES, 10.0, LASER)
    far = compose(truth, np.array([0.0, 0.0, 0.6]))  # 34 degrees off: ICP finds nothing plausible
    result = match_scan(points, far, loc.map_points())
    assert not result.accepted and np.array_equal(result.pose, far)
    # a scan of another room does not match this one
    other = np.array([[0, 0, 2, 0], [2, 0, 2, 9], [2, 9, 0, 9], [0, 9, 0, 0]], float)
    foreign = scan_points(cast(np.array([1.0, 4.0, 0.0]), other).ranges, ANGLES, 10.0, LASER)
    assert not match_scan(foreign, truth, loc.map_points()).accepted
    few = match_scan(points[:10], truth, loc.map_points(), MatchSettings())
    assert not few.accepted and "too few" in few.reason


def _tour(start: np.ndarray, corners, step_xy: float = 0.03, step_theta: float = 0.15):
    """Poses every scan (10 Hz) of a base that turns toward each corner, then drives to it."""
    pose = start.copy()
    for cx, cy in corners:
        while True:
            heading = math.atan2(cy - pose[1], cx - pose[0])
            turn = (heading - pose[2] + math.pi) % (2 * math.pi) - math.pi
            dist = math.hypot(cx - pose[0], cy - pose[1])
            if abs(turn) > 1e-3:
                pose = compose(pose, np.array([0.0, 0.0, max(-step_theta, min(step_theta, turn))]))
            elif dist > 1e-3:
                pose = compose(pose, np.array([min(step_xy, dist), 0.0, 0.0]))
            else:
                break
            yield pose


def test_localiser_corrects_drifting_odometry():
    start = np.array([2.0, 0.7, 0.0])
    odo = WheelOdometry(start, np.random.default_rng(1), OdometryNoise(trans_scale_sigma=0.05, rot_scale_sigma=0.1))
    loc = ScanLocaliser(start)
    loc.update(odo.pose, cast(start), LASER)
    true = start.copy()
    worst = 0.0
    for nxt in _tour(start, [(5.3, 0.7), (5.3, 2.5), (2.0, 2.5), (2.0, 0.7), (5.3, 0.7)]):
        odo.update(true, nxt)
        true = nxt
        loc.update(odo.pose, cast(true), LASER)
        err = relative(true, loc.estimate(odo.pose))
        worst = max(worst, math.hypot(err[0], err[1]))
    raw = relative(true, odo.pose)
    assert math.hypot(raw[0], raw[1]) > 0.1  # odometry alone drifted
    assert worst < 0.03, worst  # the matcher kept the estimate close
    assert loc.accepted > 50 and loc.rejected < loc.accepted / 10


def _tour_errors(loc: ScanLocaliser, odo: WheelOdometry, start: np.ndarray, walls: np.ndarray) -> list[float]:
    loc.update(odo.pose, cast(start, walls), LASER)
    true, errors = start.copy(), []
    for nxt in _tour(start, [(5.3, 0.7), (5.3, 2.5), (2.0, 2.5), (2.0, 0.7)]):
        odo.update(true, nxt)
        true = nxt
        loc.update(odo.pose, cast(true, walls), LASER)
        err = relative(true, loc.estimate(odo.pose))
        errors.append(math.hypot(err[0], err[1]))
    return errors


def test_the_icp_target_is_the_cells_mean_hit_not_its_centre():
    # walls 1 mm inside the 2.5 cm cells: matching to the cells' centres settles about 1.2 cm off (16 mm median
    # measured), to the mean hit about 2 mm
    start = np.array([2.0, 0.7, 0.0])
    walls = ROOM + 0.001
    errors = {}
    for mean in (True, False):
        loc = ScanLocaliser(start)
        if not mean:  # the old target: the occupied cells' centres
            loc._add_hits = lambda hits: None  # type: ignore[method-assign]
        odo = WheelOdometry(start, np.random.default_rng(2), OdometryNoise())
        errors[mean] = float(np.median(_tour_errors(loc, odo, start, walls)))
    assert errors[True] < 0.004, errors
    assert errors[False] > 3 * errors[True], errors


def test_motion_gate_measures_translation_or_rotation_against_its_thresholds():
    gate = MotionGate(0.1, 0.2)
    assert gate.reached_by(np.array([0.06, 0.08, 0.0]))  # 0.1 m: at the threshold
    assert not gate.exceeded_by(np.array([0.06, 0.08, 0.0]))
    assert gate.reached_by(np.array([0.0, 0.0, -0.2])) and not gate.exceeded_by(np.array([0.0, 0.0, -0.2]))
    assert gate.exceeded_by(np.array([0.0, 0.0, -0.21]))  # a turn alone is enough
    assert not gate.reached_by(np.array([0.05, 0.05, 0.1]))
