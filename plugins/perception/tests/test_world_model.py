"""The shared world model on synthetic scenes: detection, tracking, decoys, faults, search coverage."""

from dataclasses import replace

import numpy as np
import pytest

from capermoma_bt.perception.detection import Detector
from capermoma_bt.perception.oracle import OracleDetector
from capermoma_bt.perception.synthetic import Box, Sphere, SyntheticScene, look_at, render_frame, render_scan
from capermoma_bt.perception.world_model import WorldModel
from capermoma_bt.robot.interface import Pose2D

APPLE = Sphere((2.0, 0.0, 0.5375), 0.0375, (0.85, 0.1, 0.1), ident=1, label="apple")
DECOY = Sphere((2.0, 2.5, 0.5375), 0.0375, (0.85, 0.1, 0.1), ident=3, label="apple")
TABLE = Box((1.7, -0.3, 0.0), (2.3, 0.3, 0.5), (0.6, 0.45, 0.3), ident=2, label="table")
ROOM = ((-1.0, -2.0, 0.0), (5.0, 4.0, 2.5))


def scene(*extra):
    return SyntheticScene(spheres=[APPLE, *extra], boxes=[TABLE], room=ROOM)


def frame_at(sc, eye, target, stamp):
    return render_frame(sc, look_at(eye, target), stamp=stamp)


def scan_at(sc, xy, stamp):
    T = np.eye(4)
    T[:3, 3] = [xy[0], xy[1], 0.24]
    return render_scan(sc, T, n_beams=360, stamp=stamp)


def test_detects_tracks_and_maps_the_target():
    sc = scene()
    model = WorldModel("apple", OracleDetector(labels=["apple"], rng=np.random.default_rng(0)))
    eyes = [(0.6, -0.4, 1.0), (0.7, 0.0, 1.0), (0.6, 0.4, 1.0), (0.8, 0.2, 1.0)]
    for i, eye in enumerate(eyes):
        assert model.update(
            frame_at(sc, eye, APPLE.center, 0.1 * (i + 1)), scan_at(sc, eye, 0.1 * i), Pose2D(eye[0], eye[1], 0.0)
        )
        if i == 0:
            assert model.tracker.confirmed(1, 0.3)
            model.tracker.lock()
            model.mapping = True
    assert model.target_in_view
    assert np.linalg.norm(model.target_estimate - np.array(APPLE.center)) < 0.04
    pts, normals = model.mapper.target_cloud()
    assert len(pts) > 50
    assert np.all(np.abs(np.linalg.norm(pts - APPLE.center, axis=1) - APPLE.radius) < 0.01)
    # the table is in the occupancy grid
    rc = model.grid.world_to_cell(np.array([2.0, 0.0]))
    assert model.grid.occupied()[rc[0], rc[1]]


def test_same_stamp_is_folded_in_once():
    sc = scene()
    model = WorldModel("apple", OracleDetector(labels=["apple"]))
    f = frame_at(sc, (0.7, 0.0, 1.0), APPLE.center, 1.0)
    assert model.update(f, None, Pose2D(0.7, 0.0, 0.0))
    assert not model.update(f, None, Pose2D(0.7, 0.0, 0.0))
    assert model.stats.frames == 1


def test_locked_target_is_not_replaced_by_a_decoy():
    sc = scene(DECOY)
    model = WorldModel("apple", OracleDetector(labels=["apple"]))
    model.update(frame_at(sc, (0.7, 0.0, 1.0), APPLE.center, 0.1), None, Pose2D(0.7, 0.0, 0.0))
    model.tracker.lock()
    for i in range(5):  # now only the decoy is in view
        model.update(frame_at(sc, (1.0, 2.0, 1.0), DECOY.center, 0.2 + 0.1 * i), None, Pose2D(1.0, 2.0, 0.0))
    assert np.linalg.norm(model.target_estimate - np.array(APPLE.center)) < 0.05


class Exploding(Detector):
    name = "exploding"

    def detect(self, frame):
        raise RuntimeError("model weights corrupted")


def test_a_detector_that_raises_costs_a_frame_not_the_run():
    sc = scene()
    model = WorldModel("apple", Exploding())
    model.update(frame_at(sc, (0.7, 0.0, 1.0), APPLE.center, 0.1), None, Pose2D(0.7, 0.0, 0.0))
    assert model.stats.detector_errors == 1
    assert "model weights corrupted" in model.stats.last_detector_error
    assert model.detections == [] and not model.target_in_view


def test_nan_depth_and_target_at_the_edge_do_not_crash():
    sc = scene()
    model = WorldModel("apple", OracleDetector(labels=["apple"]))
    f = frame_at(sc, (0.7, 0.0, 1.0), APPLE.center, 0.1)
    nan = replace(f, depth=np.full_like(f.depth, np.nan))
    model.update(nan, None, Pose2D(0.7, 0.0, 0.0))
    assert model.target_estimate is None  # a detection without depth gives no 3-D point
    # the apple at the image's left edge
    edge = frame_at(sc, (0.7, -0.75, 1.0), (2.2, 0.6, 0.5), 0.2)
    model.update(edge, None, Pose2D(0.7, -0.75, 0.0))
    assert model.stats.frames == 2


def test_search_coverage_marks_what_the_camera_saw():
    sc = scene()
    model = WorldModel("apple", OracleDetector(labels=["apple"]), search_range=2.5)
    eye = (0.7, 0.0, 1.0)
    model.update(frame_at(sc, eye, (2.0, 0.0, 0.5), 0.1), scan_at(sc, eye, 0.1), Pose2D(0.7, 0.0, 0.0))
    unseen = model.search_unseen()
    table_rc = model.grid.world_to_cell(np.array([1.9, 0.0]))
    assert model.grid.occupied()[table_rc[0], table_rc[1]]
    assert not unseen[table_rc[0], table_rc[1]]  # the table top was looked at
    behind = model.grid.world_to_cell(np.array([4.5, 3.5]))  # a far corner the camera did not cover
    assert unseen[behind[0], behind[1]] or not model.grid.occupied()[behind[0], behind[1]]


@pytest.mark.parametrize("hard", [False, True])
def test_blocked_grid_is_cached_per_version(hard):
    sc = scene()
    model = WorldModel("apple", OracleDetector(labels=["apple"]))
    model.update(frame_at(sc, (0.7, 0.0, 1.0), APPLE.center, 0.1), scan_at(sc, (0.7, 0.0), 0.1), Pose2D(0.7, 0.0, 0.0))
    a = model.blocked(hard=hard)
    assert model.blocked(hard=hard) is a
    soft, hardg = model.blocked(), model.blocked(hard=True)
    assert soft.sum() > hardg.sum()  # the inflation is wider than the robot radius alone


def test_reacquire_finds_the_target_where_it_rolled_not_a_decoy():
    model = WorldModel("apple", OracleDetector(labels=["apple"]))
    model.update(frame_at(scene(), (0.7, 0.0, 1.0), APPLE.center, 0.1), None, Pose2D(0.7, 0.0, 0.0))
    model.tracker.lock()
    rolled = Sphere((2.05, -0.25, 0.5375), 0.0375, (0.85, 0.1, 0.1), ident=1, label="apple")
    near_decoy = Sphere((2.0, 0.9, 0.5375), 0.0375, (0.85, 0.1, 0.1), ident=3, label="apple")
    moved = SyntheticScene(spheres=[rolled, near_decoy], boxes=[TABLE], room=ROOM)
    model.reacquire(radius=0.6, confirmations=3)
    assert not model.tracker.locked
    for i in range(4):  # both the rolled apple and a second apple 0.9 m away are in view
        frame = frame_at(moved, (0.6, 0.3, 1.0), (2.0, 0.3, 0.5), 0.2 + 0.1 * i)
        assert len(model.detector.detect(frame)) == 2
        model.update(frame, None, Pose2D(0.6, 0.3, 0.0))
    assert model.tracker.locked
    assert np.linalg.norm(model.target_estimate[:2] - np.array(rolled.center[:2])) < 0.05
