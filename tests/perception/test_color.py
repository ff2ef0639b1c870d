import cv2
import numpy as np
import pytest

from capermoma_bt.errors import UserError
from capermoma_bt.perception import ColorDetector
from capermoma_bt.robot.interface import CameraFrame, CameraIntrinsics

H, W = 240, 320


def frame_of(rgb):
    intr = CameraIntrinsics(W, H, 268.75, 268.3, 160.0, 122.3)
    return CameraFrame(0.0, rgb, np.full((H, W), 1.0, np.float32), np.full((H, W), -1, np.int32), intr, np.eye(4))


def table_image(rng=None):
    """A grey table top with mild noise, so nothing on it is saturated."""
    rng = rng or np.random.default_rng(0)
    img = np.full((H, W, 3), (140, 135, 130), np.uint8)
    img = np.clip(img + rng.integers(-8, 9, size=img.shape), 0, 255).astype(np.uint8)
    return img


def shaded_disc(img, center, radius, rgb):
    """A disc with a darker rim and a white highlight, as a lit sphere renders."""
    yy, xx = np.mgrid[0:H, 0:W]
    r = np.hypot(xx - center[0], yy - center[1])
    inside = r <= radius
    shade = (1.0 - 0.5 * (r / radius) ** 2)[inside]
    img[inside] = (np.asarray(rgb, float)[None, :] * shade[:, None]).astype(np.uint8)
    cv2.circle(
        img, (int(center[0] - radius / 3), int(center[1] - radius / 3)), max(1, radius // 5), (255, 255, 255), -1
    )
    return inside


def iou(a, b):
    return (a & b).sum() / (a | b).sum()


def test_red_disc_is_an_apple_with_a_filled_mask():
    img = table_image()
    truth = shaded_disc(img, (120, 100), 14, (217, 25, 25))
    dets = ColorDetector(labels=["apple"]).detect(frame_of(img))
    assert len(dets) == 1
    d = dets[0]
    assert d.label == "apple" and 0.5 < d.score <= 1.0
    assert iou(d.mask, truth) > 0.9  # the highlight's hole is filled
    assert d.center() == pytest.approx((120, 100), abs=1.0)


def test_small_far_apple_is_found_and_square_red_box_is_not():
    img = table_image()
    truth = shaded_disc(img, (60, 60), 5, (217, 25, 25))
    cv2.rectangle(img, (200, 100), (230, 130), (217, 25, 25), -1)  # a red box: a decoy shape
    cv2.rectangle(img, (250, 20), (300, 34), (217, 25, 25), -1)  # a long red bar
    dets = ColorDetector(labels=["apple"]).detect(frame_of(img))
    assert len(dets) == 1
    assert iou(dets[0].mask, truth) > 0.7


def test_yellow_bottle_and_blue_cup_and_grey_noise():
    img = table_image()
    cv2.rectangle(img, (40, 60), (62, 130), (230, 190, 25), -1)  # mustard bottle, side view
    cv2.circle(img, (200, 150), 18, (26, 38, 128), -1)  # cup body
    cv2.rectangle(img, (216, 140), (226, 160), (26, 38, 128), 3)  # its handle
    dets = ColorDetector().detect(frame_of(img))
    labels = sorted(d.label for d in dets)
    assert labels == ["coffee_cup", "mustard_bottle"]
    bottle = next(d for d in dets if d.label == "mustard_bottle")
    assert bottle.box == (40, 60, 63, 131)
    assert ColorDetector().detect(frame_of(table_image())) == []


def test_two_apples_two_detections_sorted_by_score():
    img = table_image()
    shaded_disc(img, (80, 120), 8, (217, 25, 25))
    shaded_disc(img, (240, 120), 20, (217, 25, 25))
    dets = ColorDetector(labels=["apple"]).detect(frame_of(img))
    assert len(dets) == 2 and dets[0].score > dets[1].score
    assert dets[0].center()[0] == pytest.approx(240, abs=1.0)


def test_color_table_override_and_errors():
    img = table_image()
    cv2.circle(img, (100, 100), 15, (30, 200, 40), -1)  # green
    assert ColorDetector(labels=["apple"]).detect(frame_of(img)) == []
    det = ColorDetector(
        labels=["lime"], color_table={"lime": {"hsv": [[[45, 100, 50], [75, 255, 255]]], "circle_fill_min": 0.7}}
    )
    assert [d.label for d in det.detect(frame_of(img))] == ["lime"]
    with pytest.raises(UserError, match="no colour entry for pear"):
        ColorDetector(labels=["pear"])
    with pytest.raises(UserError, match="no 'hsv'"):
        ColorDetector(color_table={"pear": {"solidity_min": 0.5}})
