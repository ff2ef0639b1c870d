"""Each fault at its boundary, alone (no simulator, no trial): what it changes, and that a seed fixes it."""

from __future__ import annotations

import numpy as np
import pytest

from capermoma_bt.faults import parse_faults
from capermoma_bt.faults.base import fault_rng
from capermoma_bt.faults.camera import CameraChannel, DepthNoise, FrameDelay, FrameDrop, depth_sigma
from capermoma_bt.faults.detector import DetectorFalsePositive, DetectorMiss, FaultyDetector
from capermoma_bt.faults.inject import SERVICE, FaultInjector, FaultyRobot
from capermoma_bt.faults.program import PlannerFail
from capermoma_bt.framework.context import SkillContext
from capermoma_bt.perception.detection import Detection, Detector
from capermoma_bt.robot.interface import CameraFrame, CameraIntrinsics
from capermoma_bt.skilllib.services import behind_faults as wrap_detector
from capermoma_bt.skilllib.services import planner_fails

INTR = CameraIntrinsics(64, 48, 50.0, 50.0, 31.5, 23.5, 0.2, 5.0)


def frame(stamp: float, z: float = 2.0) -> CameraFrame:
    return CameraFrame(
        stamp=stamp,
        rgb=np.zeros((48, 64, 3), np.uint8),
        depth=np.full((48, 64), z, np.float32),
        segmentation=np.full((48, 64), -1, np.int32),
        intrinsics=INTR,
        T_map_camera=np.eye(4),
    )


def make(cls, text: str, seed: int = 1, log: list | None = None):
    spec = parse_faults(text)[0]
    return cls(spec, fault_rng(seed, spec.name), (log if log is not None else []).append)


# ---------------------------------------------------------------------------------------- camera
def test_depth_noise_scales_the_sensor_model_and_drops_pixels():
    fault = make(DepthNoise, "depth_noise:scale=3:dropout=0.1")
    out = fault.process(frame(0.0, z=2.0), 0.0)
    valid = np.isfinite(out.depth)
    # the frame had no noise of its own here: what is added is sqrt(3^2 - 1) = 2.83 model sigmas
    assert np.std(out.depth[valid] - 2.0) == pytest.approx(np.sqrt(8.0) * depth_sigma(2.0), rel=0.1)
    assert 1.0 - valid.mean() == pytest.approx(0.1, abs=0.04)
    assert (
        make(DepthNoise, "depth_noise:scale=1:dropout=0").process(frame(0.0), 0.0).depth.tolist()
        == frame(0.0).depth.tolist()
    )  # scale 1 and no drop-outs: the sensor model itself


def test_depth_noise_keeps_the_sensor_range():
    out = make(DepthNoise, "depth_noise:scale=20").process(frame(0.0, z=4.99), 0.0)
    finite = out.depth[np.isfinite(out.depth)]
    assert finite.size and finite.max() <= INTR.far and finite.min() >= INTR.near


def test_frame_drop_loses_about_p_of_the_frames():
    fault = make(FrameDrop, "frame_drop:p=0.3")
    kept = [fault.process(frame(t * 0.1), t * 0.1) is not None for t in range(2000)]
    assert 1.0 - np.mean(kept) == pytest.approx(0.3, abs=0.04) and fault.count == kept.count(False)


def test_frame_delay_delivers_each_frame_delay_seconds_late():
    fault = make(FrameDelay, "frame_delay:delay=0.5")
    delivered = []
    for k in range(20):
        now = round(k * 0.1, 3)
        out = fault.process(frame(now), now)
        delivered.append(None if out is None else out.stamp)
    assert delivered[:5] == [None] * 5
    assert delivered[5:] == pytest.approx([round(k * 0.1 - 0.5, 3) for k in range(5, 20)])


def test_the_camera_channel_keeps_the_last_frame_when_one_is_lost_and_passes_each_frame_once():
    stamps = iter([0.0, 0.0, 0.1, 0.2, 0.2, 0.3])
    current = {}

    def read():
        t = next(stamps)
        return current.setdefault(t, frame(t))

    class DropSecond(FrameDrop):
        def process(self, f, now):
            self.count += 1
            return None if f.stamp == 0.1 else f

    channel = CameraChannel(read, [make(DropSecond, "frame_drop")])
    seen = [channel.frame(0.0).stamp for _ in range(6)]
    assert seen == [0.0, 0.0, 0.0, 0.2, 0.2, 0.3]
    assert channel._stages[0].count == 4  # 0.0, 0.1, 0.2, 0.3: each new frame once


# ---------------------------------------------------------------------------------------- detector
class FixedDetector(Detector):
    """Reports one apple in every frame (a stand-in for any detector plugin)."""

    name = "fixed"

    def detect(self, frame):
        mask = np.zeros(frame.depth.shape, bool)
        mask[10:20, 10:20] = True
        return [Detection("apple", 0.9, (10, 10, 20, 20), mask)]

    def provenance(self):
        return {"detector_weights_sha256": "abc"}


def test_detector_miss_drops_detections_at_its_rate():
    det = FaultyDetector(FixedDetector(labels=["apple"]), [make(DetectorMiss, "detector_miss:p=0.3")])
    seen = [len(det.detect(frame(k * 0.1))) for k in range(2000)]
    assert 1.0 - np.mean(seen) == pytest.approx(0.3, abs=0.04)


def test_false_positives_carry_the_target_label_and_lie_in_the_image():
    fp = make(DetectorFalsePositive, "detector_false_positive:p=0.5")
    det = FaultyDetector(FixedDetector(labels=["apple"]), [fp])
    extra = 0
    for k in range(400):
        out = det.detect(frame(k * 0.1))
        assert [d.score for d in out] == sorted((d.score for d in out), reverse=True)
        for d in out:
            u0, v0, u1, v1 = d.box
            assert d.label == "apple" and 0 <= u0 < u1 <= 64 and 0 <= v0 < v1 <= 48
            assert d.mask.shape == (48, 64) and d.mask.any() and not d.mask[:, :u0].any()
        extra += len(out) - 1
    assert extra / 400 == pytest.approx(0.5, abs=0.08)


def test_the_wrapper_is_the_detector_for_everything_else():
    inner = FixedDetector(labels=["apple"])
    det = FaultyDetector(inner, [])
    assert det.name == "fixed" and det.labels == ("apple",) and det.provenance() == inner.provenance()
    assert isinstance(det, Detector) and det.wants("apple")


def test_wrap_detector_wraps_any_installed_detector_plugin_only_under_detector_faults():
    from capermoma_bt.framework.registry import load_group

    entries = load_group("capermoma_bt.detectors", Detector)
    assert {"oracle", "color"} <= set(entries)
    context = SkillContext(robot=None, clock=None, rng=np.random.default_rng(0))
    for name in ("oracle", "color"):
        plugin = entries[name].obj(labels=["apple"])
        assert wrap_detector(context, plugin) is plugin  # no faults: the detector itself
    context.services[SERVICE] = FaultInjector("detector_miss:p=1", seed=0, clock=lambda: 0.0, target_label="apple")
    for name in ("oracle", "color"):
        plugin = entries[name].obj(labels=["apple"])
        wrapped = wrap_detector(context, plugin)
        assert isinstance(wrapped, FaultyDetector) and wrapped.inner is plugin
        assert wrapped.detect(frame(0.0)) == []  # p=1: every detection missed
    context.services[SERVICE] = FaultInjector("wheel_slip", seed=0, clock=lambda: 0.0)
    plugin = entries["color"].obj(labels=["apple"])
    assert wrap_detector(context, plugin) is plugin  # faults, but none of the detector's


# ---------------------------------------------------------------------------------------- base, planner
class RecordingBase:
    def __init__(self):
        self.sent = []

    def set_base_velocity(self, vx, vy, wz):
        self.sent.append((vx, vy, wz))

    def now(self):
        return 0.0

    def base_pose(self):
        return "pose"

    def camera_frame(self):
        return frame(0.0)


def test_wheel_slip_delivers_a_seeded_fraction_of_each_command():
    injector = FaultInjector("wheel_slip:loss=0.3", seed=4, clock=lambda: 0.0)
    base = RecordingBase()
    robot = FaultyRobot(base, injector)
    for _ in range(1000):
        robot.set_base_velocity(0.2, 0.0, 0.5)
    sent = np.array(base.sent)
    assert np.all(sent[:, 0] >= 0.2 * 0.4 - 1e-12) and np.all(sent[:, 0] <= 0.2)
    assert sent[:, 0].mean() == pytest.approx(0.2 * 0.7, rel=0.05)
    assert sent[:, 2].mean() == pytest.approx(0.5 * 0.7, rel=0.05)
    assert not np.allclose(sent[:, 0] / 0.2, sent[:, 2] / 0.5)  # translation and rotation slip apart
    assert robot.base_pose() == "pose"  # everything else is the robot's


def test_planner_fails_on_its_first_calls_only():
    log = []
    fault = make(PlannerFail, "planner_fail:calls=2", log=log)
    assert [fault.fails("arm") for _ in range(4)] == [True, True, False, False]
    assert len(log) == 2
    services = {SERVICE: FaultInjector("planner_fail", seed=0, clock=lambda: 0.0)}
    assert planner_fails(services, "arm") and not planner_fails(services, "arm")
    assert not planner_fails({}, "arm")


# ---------------------------------------------------------------------------------------- determinism
def test_a_seed_fixes_what_every_fault_draws_and_faults_draw_apart():
    def run(seed: int, text: str):
        injector = FaultInjector(text, seed=seed, clock=lambda: 0.0, target_label="apple")
        det = injector.wrap_detector(FixedDetector(labels=["apple"]))
        base = RecordingBase()
        robot = FaultyRobot(base, injector)
        out = []
        for k in range(50):
            f = frame(k * 0.1)
            out.append([(d.box, d.score) for d in det.detect(f)])
            robot.set_base_velocity(0.2, 0.0, 0.1)
        noisy = (
            injector.faults["depth_noise"].process(frame(0.0), 0.0).depth if "depth_noise" in injector.faults else None
        )
        return out, base.sent, noisy

    text = "detector_miss,detector_false_positive,wheel_slip,depth_noise"
    a, b = run(7, text), run(7, text)
    assert a[0] == b[0] and a[1] == b[1] and np.array_equal(a[2], b[2], equal_nan=True)
    assert run(8, text)[0] != a[0]
    # each fault has its own stream: adding one leaves another's draws as they were
    alone = run(7, "wheel_slip")
    assert alone[1] == a[1]
