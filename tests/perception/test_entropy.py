import math

import numpy as np
import pytest

from capermoma_bt.perception import EntropyHeadPolicy, cell_angles, grid_entropies, image_entropy, interpolate_angle


def test_entropy_of_known_histograms():
    assert image_entropy(np.zeros((8, 8), np.uint8)) == 0.0
    half = np.zeros((8, 8), np.uint8)
    half[:, 4:] = 255
    assert image_entropy(half) == pytest.approx(1.0)
    four = np.repeat(np.array([0, 10, 20, 30], np.uint8), 16).reshape(8, 8)
    assert image_entropy(four) == pytest.approx(2.0)
    every = np.arange(256, dtype=np.uint8).reshape(16, 16)
    assert image_entropy(every) == pytest.approx(8.0)
    # p = (1/2, 1/4, 1/4): H = 0.5 + 0.5 + 0.5 = 1.5 bits
    mixed = np.array([0, 0, 1, 2], np.uint8).reshape(2, 2)
    assert image_entropy(mixed) == pytest.approx(1.5)


def test_grid_entropies_per_cell_with_uneven_sizes():
    img = np.zeros((10, 11), np.uint8)  # rows split 3/3/4, columns 3/4/4
    img[0:3, 0:3] = np.array([[0, 255, 0], [255, 0, 255], [0, 255, 0]])  # 5 zeros, 4 x 255
    img[6:10, 7:11] = np.arange(16).reshape(4, 4)  # 16 distinct values
    ent = grid_entropies(img)
    p = np.array([5, 4]) / 9
    assert ent[0, 0] == pytest.approx(float(-(p * np.log2(p)).sum()))
    assert ent[2, 2] == pytest.approx(4.0)
    assert ent[1, 1] == 0.0 and ent[0, 2] == 0.0
    rgb = np.stack([img] * 3, axis=-1)
    assert np.allclose(grid_entropies(rgb), ent)


def test_interpolation_equations():
    assert interpolate_angle(0, 3, -1.57, 1.57) == -1.57
    assert interpolate_angle(1, 3, -1.57, 1.57) == 0.0
    assert interpolate_angle(2, 3, -1.57, 1.57) == 1.57
    # Left column -> positive pan (turn left), top row -> positive tilt (look up).
    assert cell_angles(0, 0) == (1.57, 0.17)
    assert cell_angles(1, 1) == (0.0, 0.0)
    assert cell_angles(2, 2) == (-1.57, -0.17)
    assert cell_angles(2, 1) == (0.0, -0.17)


def textured_in_cell(row, col, shape=(240, 320), seed=0):
    img = np.full(shape, 100, np.uint8)
    h, w = shape[0] // 3, shape[1] // 3
    img[row * h : (row + 1) * h, col * w : (col + 1) * w] = np.random.default_rng(seed).integers(0, 256, (h, w))
    return img


def test_absolute_policy_turns_to_the_highest_entropy_cell_then_dwells():
    pol = EntropyHeadPolicy(dwell_calls=2)
    img = textured_in_cell(0, 2)  # top right
    assert pol.next_target(img, 0.0, 0.0) == (-1.57, 0.17)
    assert pol.last_cell == (0, 2)
    other = textured_in_cell(2, 0)
    # Not reached yet: the target holds whatever the image shows.
    assert pol.next_target(other, -0.5, 0.1) == (-1.57, 0.17)
    # Reached: dwell two calls, then decide on the new image.
    assert pol.next_target(other, -1.56, 0.17) == (-1.57, 0.17)
    assert pol.next_target(other, -1.57, 0.17) == (-1.57, 0.17)
    assert pol.next_target(other, -1.57, 0.17) == (1.57, -0.17)


def test_policy_holds_when_no_cell_beats_the_centre():
    pol = EntropyHeadPolicy(dwell_calls=0, min_gain_bits=0.5)
    flat = np.full((90, 90), 7, np.uint8)
    assert pol.next_target(flat, 0.3, -0.1) == (0.3, -0.1)
    assert pol.last_cell is None
    img = textured_in_cell(1, 1, (90, 90))
    assert pol.next_target(img, 0.3, -0.1) == (0.0, 0.0)  # the centre itself wins


def test_relative_policy_steps_by_the_cell_angle():
    hfov, vfov = math.radians(60), math.radians(45)
    pol = EntropyHeadPolicy(mode="relative", hfov=hfov, vfov=vfov, dwell_calls=0)
    pan, tilt = pol.next_target(textured_in_cell(0, 0), 0.2, 0.0)
    # Cell centre at 2/3 of the half-image to the left and up.
    assert pan == pytest.approx(0.2 + math.atan(2 / 3 * math.tan(hfov / 2)))
    assert tilt == pytest.approx(0.17)  # clipped to the tilt range
    pol.reset()
    pan, tilt = pol.next_target(textured_in_cell(1, 2), 1.5, 0.0)
    assert pan == pytest.approx(1.5 - math.atan(2 / 3 * math.tan(hfov / 2))) and tilt == 0.0
    with pytest.raises(ValueError):
        EntropyHeadPolicy(mode="spiral")


def test_unreachable_target_is_given_up():
    pol = EntropyHeadPolicy(dwell_calls=0, max_wait_calls=3)
    img = textured_in_cell(0, 0)
    assert pol.next_target(img, 0.0, 0.0) == (1.57, 0.17)
    for _ in range(3):
        assert pol.next_target(textured_in_cell(2, 2), 0.0, 0.0) == (1.57, 0.17)
    assert pol.next_target(textured_in_cell(2, 2), 0.0, 0.0) == (-1.57, -0.17)
