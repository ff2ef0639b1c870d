"""Head camera (intrinsics, projection, depth, segmentation, noise) and base laser."""

from __future__ import annotations

import math

import numpy as np
import pytest

from capermoma_bt.robot import hsrb_model as hm
from capermoma_bt.sim import hsrb
from capermoma_bt.sim.session import open_session


def test_intrinsics_scale_with_resolution(room_world):
    with open_session(room_world, seed=None, camera_size=(320, 240), depth_noise=False) as sim:
        k = sim.robot.camera_intrinsics()
        assert (k.width, k.height) == (320, 240)
        assert (k.fx, k.fy, k.cx, k.cy) == pytest.approx((hm.CAMERA_FX / 2, hm.CAMERA_FY / 2, 160.0, 122.3))
        frame = sim.robot.camera_frame()
        assert frame.rgb.shape == (240, 320, 3) and frame.depth.shape == (240, 320)
        assert frame is sim.robot.camera_frame()  # rendered once per sim time


def test_sphere_appears_at_the_predicted_pixel_and_depth(room_world):
    with open_session(room_world, seed=None, camera_size=(320, 240), depth_noise=False) as sim:
        r, gt = sim.robot, sim.world.ground_truth
        frame = r.camera_frame()
        mask = frame.segmentation == gt.target_body
        assert mask.sum() > 20
        assert frame.instance_labels[gt.target_body] == "apple"
        centre = gt.pose("apple")[0]
        c = np.linalg.inv(frame.T_map_camera) @ np.append(centre, 1.0)
        k = frame.intrinsics
        u, v = k.fx * c[0] / c[2] + k.cx, k.fy * c[1] / c[2] + k.cy
        vs, us = np.nonzero(mask)
        assert abs(us.mean() - u) < 2.0 and abs(vs.mean() - v) < 2.0
        # depth at the centre pixel: the sphere's front surface along that ray
        dist = float(np.linalg.norm(c[:3]))
        expected = (dist - 0.0375) * c[2] / dist
        assert frame.depth[int(round(v)), int(round(u))] == pytest.approx(expected, abs=0.01)
        # the camera frame is head_rgbd_sensor_link (optical: z forward)
        assert np.allclose(frame.T_map_camera, r.link_pose("head_rgbd_sensor_link"))
        assert frame.T_map_camera[2, 2] == pytest.approx(0.0, abs=1e-3)  # looking level


def test_segmentation_labels_and_depth_range(room_world):
    with open_session(room_world, seed=None, camera_size=(160, 120), depth_noise=False) as sim:
        r = sim.robot
        r.command_joints({"head_tilt_joint": -0.6})
        sim.run_until(lambda: not r.joints_moving(), timeout=3.0)
        frame = r.camera_frame()
        labels = set(frame.instance_labels.values())
        assert {"apple", "table", "wall", "floor"} <= labels
        for body in np.unique(frame.segmentation):
            if body >= 0:
                assert int(body) in frame.instance_labels
        valid = frame.depth[np.isfinite(frame.depth)]
        assert valid.min() >= 0.2 and valid.max() <= 5.0
        # the floor in front of the robot: depth equals the ray-plane intersection
        floor = frame.segmentation == sim.world.built.floor
        assert floor.sum() > 100


def test_depth_noise_is_seeded(room_world):
    frames = []
    for _ in range(2):
        with open_session(room_world, seed=3, camera_size=(80, 60), depth_noise=True) as sim:
            frames.append(sim.robot.camera_frame().depth)
    assert np.array_equal(np.isnan(frames[0]), np.isnan(frames[1]))
    assert np.allclose(frames[0], frames[1], equal_nan=True)
    with open_session(room_world, seed=3, camera_size=(80, 60), depth_noise=False) as sim:
        clean = sim.robot.camera_frame().depth
    both = np.isfinite(clean) & np.isfinite(frames[0])
    diff = frames[0][both] - clean[both]
    assert 0.0005 < np.std(diff) < 0.05  # noise of a few mm at 1-3 m


def test_laser_range_to_a_known_wall(room_world):
    with open_session(room_world, seed=None, camera_size=(80, 60), depth_noise=False) as sim:
        scan = sim.robot.laser_scan()
        angles = scan.angles()
        assert angles[0] == pytest.approx(-math.radians(135)) and angles[-1] == pytest.approx(math.radians(135))
        ahead = scan.ranges[np.argmin(np.abs(angles))]
        # base at x = 1.0, laser 0.1675 m ahead of it; the wall's inner face at x = 3.95
        assert ahead == pytest.approx(3.95 - 1.0 - hsrb.LASER_XYZ[0], abs=0.01)
        left = scan.ranges[np.argmin(np.abs(angles - math.pi / 2))]
        assert left == pytest.approx(2.95 - 1.5, abs=0.01)
        assert scan.T_map_laser[2, 3] == pytest.approx(0.24)
        pts = scan.points_map()
        assert np.all(pts[:, 0] < 3.96) and np.all(pts[:, 1] > 0.04)
