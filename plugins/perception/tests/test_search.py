"""SearchTarget on the stand-in robot: the head sweeps far and near, down to the floor, and takes the
lost target again where it lies now, not where its map said."""

from __future__ import annotations

import numpy as np
import pytest

from capermoma_bt.framework.runner import run_tree
from capermoma_bt.perception.detection import Detection
from capermoma_bt.perception.projection import in_image, project
from capermoma_bt.perception.world_model import WorldModel
from capermoma_bt.skilllib.services import WORLD_MODEL
from capermoma_bt.testing import catalog_with, load_tree_text, standin_context
from capermoma_bt_perception_skills.search import SearchTarget, parse_angles, sweep_poses


class FloorPointDetector:
    """Reports an 'apple' at a fixed floor point whenever that point is in the image (and records the tilts)."""

    def __init__(self, point: tuple[float, float, float] | None) -> None:
        self.point = None if point is None else np.asarray(point, float)
        self.tilts: list[float] = []

    def detect(self, frame):
        # the camera's optical z axis: its downward pitch tells how far down the head looks
        self.tilts.append(float(np.arcsin(frame.T_map_camera[2, 2])))
        if self.point is None:
            return []
        u, v, z = project(self.point, frame)
        if z <= 0 or not in_image(u, v, frame, margin_px=4):
            return []
        h, w = frame.depth.shape
        vv, uu = np.mgrid[0:h, 0:w]
        mask = (uu - u) ** 2 + (vv - v) ** 2 <= 9.0
        box = (int(u) - 3, int(v) - 3, int(u) + 4, int(v) + 4)
        return [Detection("apple", 0.9, box, mask)]


class HiddenFromHereDetector(FloorPointDetector):
    """Reports the point only to a camera beyond ``min_x`` (the clutter hides it from the robot's side)."""

    def __init__(self, point: tuple[float, float, float], min_x: float) -> None:
        super().__init__(point)
        self.min_x = min_x

    def detect(self, frame):
        if frame.T_map_camera[0, 3] < self.min_x:
            self.tilts.append(float(np.arcsin(frame.T_map_camera[2, 2])))
            return []
        return super().detect(frame)


def _run(tmp_path, detector, last_known=(1.5, 0.0, 0.75), max_sim_time=120.0, attrs=""):
    context, robot = standin_context(seed=3)
    model = WorldModel("apple", detector)
    model._last_known = np.asarray(last_known, float)  # where the map said the target was
    model.mapper.integrate = lambda *a, **k: None  # the stand-in's room has no object surface to map
    context.services[WORLD_MODEL] = model
    doc = load_tree_text(tmp_path, f'<SearchTarget name="Search" target_point="{{found}}" {attrs}/>', wrap=True)
    result = run_tree(
        doc,
        context,
        robot,
        catalog=catalog_with({"SearchTarget": SearchTarget}),
        skills={"SearchTarget": SearchTarget},
        viz="none",
        max_sim_time=max_sim_time,
    )
    return result, model, robot


def test_finds_a_target_on_the_floor_beside_the_robot(tmp_path):
    # the apple rolled to the floor 0.7 m to the robot's right, 1.6 m from where it was mapped
    detector = FloorPointDetector((0.2, -0.7, 0.0))
    result, model, robot = _run(tmp_path, detector, attrs='spots_first="false"')
    assert result.outcome == "SUCCESS", result.failures
    assert model.tracker.locked
    est = model.target_estimate
    assert np.hypot(est[0] - 0.2, est[1] + 0.7) < 0.05
    assert not model.map_published  # the old map is forgotten: MapObject maps it where it is
    q = robot.joint_positions()
    assert q["head_pan_joint"] < -0.5  # it turned the head to the right to see it
    assert robot.base_velocity() == (0.0, 0.0, 0.0)  # the search stands still


def test_ignores_a_look_alike_beyond_the_search_radius(tmp_path):
    # an apple-coloured thing 3 m from the last estimate is not the target that fell
    detector = FloorPointDetector((-1.5, 0.2, 0.0))
    result, model, _ = _run(tmp_path, detector)
    assert result.outcome == "FAILURE"
    assert not model.tracker.locked


def test_sweeps_every_pose_down_to_the_floor_then_fails(tmp_path):
    detector = FloorPointDetector(None)
    result, model, robot = _run(tmp_path, detector, attrs='max_spots="0"')
    assert result.outcome == "FAILURE"
    assert any("target_lost: not seen from 21 head poses here" in str(f) for f in result.failures), result.failures
    assert min(detector.tilts) < -0.85  # it looked down at the floor near the robot
    assert max(detector.tilts) > -0.35  # and out across the room
    assert result.sim_time < 60.0


def test_drives_to_search_spots_when_the_sweep_here_fails(tmp_path):
    # the apple lies below its table, hidden from every camera pose this side of x = 1.8 m
    detector = HiddenFromHereDetector((1.5, 0.1, 0.0), min_x=1.8)
    result, model, robot = _run(tmp_path, detector, max_sim_time=240.0)
    assert result.outcome == "SUCCESS", result.failures
    assert model.tracker.locked
    est = model.target_estimate
    assert np.hypot(est[0] - 1.5, est[1] - 0.1) < 0.05
    pose = robot.base_pose()
    assert pose.x > 1.8  # it drove round to the far side to see it
    assert robot.base_velocity() == (0.0, 0.0, 0.0)


def test_drives_to_the_search_spots_before_sweeping_here(tmp_path):
    # the gaze watched the last estimate from here already: the other sides of its table come first
    detector = HiddenFromHereDetector((1.5, 0.1, 0.0), min_x=1.8)
    result, model, robot = _run(tmp_path, detector, max_sim_time=240.0)
    assert result.outcome == "SUCCESS", result.failures
    assert robot.base_pose().x > 1.8
    # no frame looked down at the floor beside the robot (the wide sweep's -0.95 row) before it was found
    assert min(detector.tilts) > -0.9
    swept_first = HiddenFromHereDetector((1.5, 0.1, 0.0), min_x=1.8)
    slower, _, _ = _run(tmp_path, swept_first, max_sim_time=240.0, attrs='spots_first="false"')
    assert slower.outcome == "SUCCESS", slower.failures
    assert result.sim_time < slower.sim_time - 20.0  # the wide sweep here takes ~30 s of head motion


def test_sweeps_here_when_no_search_spot_is_left(tmp_path):
    # the only spot is tried first; the wide sweep where the robot then stands finds what lies near it
    detector = FloorPointDetector((0.2, -0.7, 0.0))
    result, model, robot = _run(tmp_path, detector, attrs='max_spots="0"')
    assert result.outcome == "SUCCESS", result.failures
    assert robot.joint_positions()["head_pan_joint"] < -0.5


def test_gives_up_after_the_search_spots(tmp_path):
    detector = FloorPointDetector(None)
    result, _, robot = _run(tmp_path, detector, attrs='max_spots="2"', max_sim_time=240.0)
    assert result.outcome == "FAILURE"
    assert any("head poses here and at 2 search spots" in str(f) for f in result.failures), (
        result.failures
    )  # 21 here and 10 at each spot
    assert any("not seen from 41 head poses" in str(f) for f in result.failures), result.failures
    assert robot.base_velocity() == (0.0, 0.0, 0.0)


def test_sweep_poses_snake_and_clip():
    assert sweep_poses([0.0, 1.0], [-0.5, -1.0]) == [(0.0, -0.5), (1.0, -0.5), (1.0, -1.0), (0.0, -1.0)]
    assert parse_angles("0, 2.5,-5", "head_pan_joint") == [0.0, 1.75, -3.84]
    with pytest.raises(ValueError):
        parse_angles(" , ", "head_tilt_joint")
