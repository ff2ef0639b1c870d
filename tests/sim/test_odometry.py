"""SimRobot under --sensing odometry: skills see the estimate, which stays close to the truth; off, the truth."""

from __future__ import annotations

import math

import numpy as np
import pytest

from capermoma_bt.localisation import MatchSettings
from capermoma_bt.localisation.odometry import relative
from capermoma_bt.robot import hsrb_model as hm
from capermoma_bt.robot.interface import Pose2D
from capermoma_bt.robot.sensing import DEFAULT_SENSING, Sensing, parse_sensing
from capermoma_bt.sim.session import open_session


def _drive(sim, legs) -> list[float]:
    """Drive ``legs`` (relative forward m, turn rad) with move_base_to; the localisation error after each 0.1 s."""
    errors = []
    for forward, turn in legs:
        b = sim.robot.base_pose()
        goal = Pose2D(b.x + forward * math.cos(b.theta), b.y + forward * math.sin(b.theta), b.theta + turn)
        sim.robot.move_base_to(goal)
        for _ in range(200):
            sim.step(0.1)
            err = sim.robot.localisation_error()
            errors.append(err[0] if err is not None else 0.0)
            if not sim.robot.base_moving():
                break
    return errors


def test_odometry_estimate_stays_close_and_is_what_skills_see(room_world):
    with open_session(
        room_world, seed=3, camera_size=(80, 60), depth_noise=False, sensing=Sensing(odometry=True)
    ) as sim:
        r = sim.robot
        errors = _drive(sim, [(1.2, 0.0), (0.0, math.pi / 2), (0.6, 0.0), (0.0, math.pi), (1.0, -math.pi / 2)])
        assert len(errors) > 50
        assert max(errors) < 0.03  # scan matching holds the estimate within 3 cm
        loc = r._loc
        assert loc is not None and loc.localiser.accepted > 20
        assert loc.odometry.distance > 2.5
        est, true = r.base_pose(), r.ground_truth_base_pose()
        assert (est.x, est.y, est.theta) != (true.x, true.y, true.theta)  # skills do not get the truth
        assert sim.world.ground_truth.base_pose() == true
        # every pose the robot reports comes from the estimate: base joints, links, camera, laser
        q = r.joint_positions()
        assert (q["odom_x_joint"], q["odom_y_joint"]) == pytest.approx((est.x, est.y), abs=1e-12)
        base = r.link_pose("base_link")
        assert base[:2, 3] == pytest.approx([est.x, est.y], abs=1e-6)  # link states are float32-precise
        assert not np.allclose(base, r.ground_truth_link_pose("base_link"), atol=1e-9)
        cam = r.camera_frame().T_map_camera
        assert cam == pytest.approx(r.link_pose("head_rgbd_sensor_link"), abs=1e-9)
        assert r.laser_scan().T_map_laser == pytest.approx(r.link_pose("base_range_sensor_link"), abs=1e-9)
        # the robot's own map is built at the estimate: what the laser truly hits now is on the map, within cm
        scan = r.laser_scan()
        truth_scan = type(scan)(
            scan.stamp,
            scan.angle_min,
            scan.angle_increment,
            scan.ranges,
            scan.range_max,
            r.ground_truth_link_pose("base_range_sensor_link"),
        )
        hits = truth_scan.points_map()
        occupied = loc.localiser.map_points()
        gaps = np.sqrt(((hits[:, None, :] - occupied[None, :, :]) ** 2).sum(-1)).min(axis=1)
        assert len(hits) > 300 and np.median(gaps) < 0.02 and np.percentile(gaps, 90) < 0.04


def test_odometry_alone_drifts(room_world):
    """The same drive with the scan matcher's gates shut: the estimate is odometry only and drifts."""
    with open_session(
        room_world, seed=3, camera_size=(80, 60), depth_noise=False, sensing=Sensing(odometry=True)
    ) as sim:
        loc = sim.robot._loc
        assert loc is not None
        loc.localiser.settings = MatchSettings(min_fitness=2.0)
        _drive(sim, [(1.2, 0.0), (0.0, math.pi / 2), (0.6, 0.0), (0.0, math.pi), (1.0, -math.pi / 2)])
        assert loc.localiser.accepted == 0
        raw = relative(sim.robot._true_base(), loc.odometry.pose)
        assert raw.any() and np.array_equal(loc.estimate(), loc.odometry.pose)
        assert sim.robot.localisation_error()[0] == pytest.approx(math.hypot(raw[0], raw[1]), abs=1e-12)


def test_the_default_sensing_localises():
    assert parse_sensing(None).odometry and DEFAULT_SENSING == "honest"


def test_ideal_sensing_reports_the_true_pose(room_world):
    with open_session(
        room_world, seed=3, camera_size=(80, 60), depth_noise=False, sensing=parse_sensing("ideal")
    ) as sim:
        r = sim.robot
        assert r._loc is None and r.localisation_error() is None
        _drive(sim, [(0.5, 0.5)])
        true = r.ground_truth_base_pose()
        assert r.base_pose() == true
        x, y, t = (p for p in (r.joint_positions()[n] for n in hm.BASE_JOINTS))
        assert (x, y, math.remainder(t - true.theta, 2 * math.pi)) == pytest.approx((true.x, true.y, 0.0), abs=1e-12)
        assert np.array_equal(r.link_pose("hand_palm_link"), r.ground_truth_link_pose("hand_palm_link"))
        assert np.array_equal(r.laser_scan().T_map_laser, r.ground_truth_link_pose("base_range_sensor_link"))
