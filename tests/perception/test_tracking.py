import numpy as np

from capermoma_bt.perception import Detection, OracleDetector, TargetTracker
from capermoma_bt.perception.synthetic import Box, Sphere, SyntheticScene, look_at, render_frame

APPLE = np.array([2.0, 0.0, 0.80])
DECOY = np.array([2.0, 1.6, 0.80])  # a second "apple" on another table


def scene(with_decoy=True):
    spheres = [Sphere(tuple(APPLE), 0.04, (0.85, 0.1, 0.1), 5, "apple")]
    if with_decoy:
        spheres.append(Sphere(tuple(DECOY), 0.04, (0.85, 0.1, 0.1), 7, "apple"))
    return SyntheticScene(
        spheres=spheres,
        boxes=[
            Box((1.7, -0.4, 0.0), (2.3, 0.4, 0.76), (0.5, 0.35, 0.2), 3, "table"),
            Box((1.7, 1.2, 0.0), (2.3, 2.0, 0.76), (0.5, 0.35, 0.2), 4, "table"),
        ],
        room=((-3, -3, 0), (4, 3.5, 2.5)),
    )


def test_locks_on_the_real_target_despite_false_positives():
    sc = scene(with_decoy=False)
    det = OracleDetector(labels=["apple"], false_positive_rate=0.6, miss_rate=0.1, rng=np.random.default_rng(4))
    tracker = TargetTracker("apple", lock_after=4, lock_min_score=0.3)
    for i in range(30):
        f = render_frame(sc, look_at((0.4, -0.2 + 0.01 * i, 1.1), APPLE), stamp=0.1 * i)
        tracker.update(f, det.detect(f))
        if tracker.locked:
            break
    assert tracker.locked
    assert np.linalg.norm(tracker.estimate - APPLE) < 0.05
    assert tracker.confirmed(4, 0.3)


def test_decoy_rejected_once_locked_and_mapping_gets_the_target_mask():
    sc = scene()
    det = OracleDetector(labels=["apple"])
    tracker = TargetTracker("apple")
    # Only the real apple in view first (camera looks at it from the left).
    for i in range(3):
        f = render_frame(sc, look_at((0.5, -0.2, 1.1), APPLE), stamp=i)
        dets = det.detect(f)
        assert len(dets) == 1
        tracker.update(f, dets)
    assert tracker.confirmed(3, 0.2) and tracker.lock()
    # Now both apples in view, the decoy nearer and bigger (higher score).
    f = render_frame(sc, look_at((0.0, 1.2, 1.2), (2.0, 0.8, 0.8)), stamp=5)
    dets = det.detect(f)
    assert len(dets) == 2 and np.any(dets[0].mask & (f.segmentation == 7))
    up = tracker.update(f, dets)
    assert up.detection is not None and np.array_equal(up.detection.mask, f.segmentation == 5)
    assert len(up.rejected) == 1 and np.array_equal(up.rejected[0].mask, f.segmentation == 7)
    assert np.linalg.norm(tracker.estimate - APPLE) < 0.05
    assert len(tracker.hypotheses) == 1


def test_before_lock_the_longest_streak_wins_and_a_seen_miss_breaks_it():
    sc = scene()
    det = OracleDetector(labels=["apple"])
    tracker = TargetTracker("apple")
    both = look_at((0.6, 1.0, 1.1), (2.0, 0.8, 0.8))
    apple_only = look_at((0.5, -0.2, 1.1), APPLE)
    f = render_frame(sc, both)
    tracker.update(f, det.detect(f))
    assert len(tracker.hypotheses) == 2
    # The decoy is in view but the detector "misses" it twice; the apple is confirmed.
    for i in range(2):
        f = render_frame(sc, both, stamp=1 + i)
        tracker.update(f, [d for d in det.detect(f) if np.any(d.mask & (f.segmentation == 5))])
    best = tracker.best()
    assert np.linalg.norm(best.position - APPLE) < 0.05 and len(best.streak) == 3
    decoy = next(h for h in tracker.hypotheses if h is not best)
    assert decoy.streak == [] and decoy.misses == 2
    # Out of view is not a miss: looking at the apple only keeps the decoy's record.
    f = render_frame(sc, apple_only, stamp=4)
    assert not tracker.expected_visible(decoy.position, f)
    tracker.update(f, det.detect(f))
    assert decoy.misses == 2


def test_duplicates_low_scores_and_region():
    sc = scene(with_decoy=False)
    f = render_frame(sc, look_at((0.4, 0.0, 1.1), APPLE))
    d = OracleDetector(labels=["apple"]).detect(f)[0]
    left, right = d.mask.copy(), d.mask.copy()
    cols = np.nonzero(d.mask.any(axis=0))[0]
    mid = cols[len(cols) // 2]
    left[:, mid:] = False
    right[:, :mid] = False
    halves = [Detection("apple", 0.8, d.box, left), Detection("apple", 0.7, d.box, right)]
    tracker = TargetTracker("apple", min_score=0.5)
    up = tracker.update(f, halves + [Detection("apple", 0.2, d.box, d.mask), Detection("pear", 0.9, d.box, d.mask)])
    assert len(tracker.hypotheses) == 1 and up.detection is halves[0]
    assert len(up.rejected) == 2  # the split half and the low score; the pear is not a candidate
    fenced = TargetTracker("apple", region=lambda p: p[1] > 1.0)
    assert fenced.update(f, [d]).detection is None and fenced.estimate is None


def test_empty_updates_are_fine():
    sc = scene(with_decoy=False)
    f = render_frame(sc, look_at((0.4, 0.0, 1.1), APPLE))
    tracker = TargetTracker("apple")
    up = tracker.update(f, [])
    assert up.detection is None and not up.expected_visible and tracker.estimate is None
    assert not tracker.confirmed(1, 0.0) and not tracker.lock()
