import numpy as np
import pytest

from capermoma_bt.errors import UserError
from capermoma_bt.perception import Detection, OracleDetector, box_from_mask
from capermoma_bt.perception.synthetic import Box, Sphere, SyntheticScene, look_at, render_frame


def scene_frame():
    scene = SyntheticScene(
        spheres=[
            Sphere((2.0, 0.0, 0.80), 0.04, (0.85, 0.1, 0.1), 5, "apple"),
            Sphere((2.0, 0.3, 0.80), 0.05, (0.1, 0.7, 0.2), 6, "lime"),
        ],
        boxes=[Box((1.7, -0.4, 0.0), (2.3, 0.6, 0.76), (0.5, 0.35, 0.2), 3, "table")],
        room=((-3, -3, 0), (4, 3, 2.5)),
    )
    return render_frame(scene, look_at((0.5, 0.0, 1.1), (2.0, 0.0, 0.8)))


def test_detection_center_and_box_from_mask():
    mask = np.zeros((10, 12), bool)
    mask[2:5, 3:9] = True
    assert box_from_mask(mask) == (3, 2, 9, 5)
    assert box_from_mask(np.zeros((4, 4), bool)) is None
    det = Detection("apple", 0.9, (3, 2, 9, 5), mask)
    assert det.center() == (5.5, 3.0)
    assert det.pixel_count() == 18


def test_unknown_parameter_is_a_user_error():
    with pytest.raises(UserError, match="unknown parameter.*miss_rat"):
        OracleDetector(miss_rat=0.1)


def test_oracle_reports_ground_truth_exactly():
    frame = scene_frame()
    dets = OracleDetector(labels=["apple"]).detect(frame)
    assert len(dets) == 1
    d = dets[0]
    truth = frame.segmentation == 5
    assert d.label == "apple" and np.array_equal(d.mask, truth)
    assert d.box == box_from_mask(truth)
    n = int(truth.sum())
    assert d.score == pytest.approx(1 - np.exp(-n / 150.0))


def test_oracle_all_labels_sorted_by_score_and_min_pixels():
    frame = scene_frame()
    dets = OracleDetector().detect(frame)
    assert {d.label for d in dets} == {"apple", "lime", "table"}
    assert [d.score for d in dets] == sorted((d.score for d in dets), reverse=True)
    apple_pixels = int((frame.segmentation == 5).sum())
    dets = OracleDetector(labels=["apple"], min_pixels=apple_pixels + 1).detect(frame)
    assert dets == []


def test_oracle_miss_rate_is_seeded_and_roughly_right():
    frame = scene_frame()
    assert OracleDetector(labels=["apple"], miss_rate=1.0).detect(frame) == []
    det = OracleDetector(labels=["apple"], miss_rate=0.3, rng=np.random.default_rng(7))
    seen = sum(len(det.detect(frame)) for _ in range(400))
    assert 0.62 * 400 < seen < 0.78 * 400
    again = OracleDetector(labels=["apple"], miss_rate=0.3, rng=np.random.default_rng(7))
    assert sum(len(again.detect(frame)) for _ in range(400)) == seen


def test_oracle_false_positives_carry_the_target_label_elsewhere():
    frame = scene_frame()
    det = OracleDetector(labels=["apple"], false_positive_rate=1.0, rng=np.random.default_rng(1))
    truth = frame.segmentation == 5
    on_object = on_background = 0
    for _ in range(40):
        dets = det.detect(frame)
        assert len(dets) == 2 and all(d.label == "apple" for d in dets)
        fp = [d for d in dets if not np.array_equal(d.mask, truth)]
        assert len(fp) == 1
        f = fp[0]
        assert 0.3 <= f.score <= 0.9 and f.box == box_from_mask(f.mask)
        if np.array_equal(f.mask, frame.segmentation == 6) or np.array_equal(f.mask, frame.segmentation == 3):
            on_object += 1
        else:
            on_background += 1
    assert on_object > 5 and on_background > 5


def test_oracle_box_noise():
    frame = scene_frame()
    truth_box = box_from_mask(frame.segmentation == 5)
    det = OracleDetector(labels=["apple"], box_noise_px=2.0, rng=np.random.default_rng(3))
    boxes = np.array([det.detect(frame)[0].box for _ in range(200)])
    assert not np.all(boxes == truth_box)
    assert np.allclose(boxes.mean(axis=0), truth_box, atol=0.5)
    assert 1.5 < boxes[:, 0].std() < 2.5
    assert np.all(boxes[:, 2] > boxes[:, 0]) and np.all(boxes[:, 3] > boxes[:, 1])
