"""Held, missed and slipped from synthetic hand and wrist readings (the grasp_sensing step's decisions)."""

from __future__ import annotations

import pytest

from capermoma_bt.grasping.grasp_state import (
    CREEP_M,
    EMPTY_WIDTH,
    GRIP_MAX_N,
    GRIP_MIN_N,
    MIN_WEIGHT_N,
    SLIP_PERSIST_S,
    GraspVerdict,
    HoldMonitor,
    after_closing,
    after_lift,
    grip_force_for_weight,
)

SQUEEZE = 12.0 * 0.073  # the torque limit of a 12 N close (N m)


def test_fingers_stalled_apart_on_an_object_hold_it() -> None:
    assert after_closing(width=0.074, effort=SQUEEZE, effort_limit=SQUEEZE) is GraspVerdict.HELD


@pytest.mark.parametrize(
    ("width", "effort"),
    [
        (0.0, 0.0),  # closed onto each other, at the target, not pushing
        (0.0, SQUEEZE),  # closed onto each other and pressing
        (EMPTY_WIDTH, SQUEEZE),  # a hair apart: nothing graspable between them
        (0.05, 0.1 * SQUEEZE),  # stopped apart but not pushing: not stalled on anything
    ],
)
def test_fingers_that_met_or_do_not_push_missed(width: float, effort: float) -> None:
    assert after_closing(width=width, effort=effort, effort_limit=SQUEEZE) is GraspVerdict.MISSED


def test_no_torque_limit_is_no_grasp() -> None:
    assert after_closing(width=0.07, effort=0.5, effort_limit=0.0) is GraspVerdict.MISSED


def test_the_weight_on_lift_decides_held_or_slipped() -> None:
    assert after_lift(width=0.074, load=1.45) is GraspVerdict.HELD  # a 150 g apple
    assert after_lift(width=0.074, load=0.05) is GraspVerdict.SLIPPED  # pinched, but nothing came up
    assert after_lift(width=0.0, load=1.45) is GraspVerdict.SLIPPED  # the fingers closed: it fell
    assert after_lift(width=0.074, load=MIN_WEIGHT_N) is GraspVerdict.HELD


def test_carrying_a_brief_dip_is_not_a_slip_but_a_lasting_loss_is() -> None:
    monitor = HoldMonitor(weight=1.45)
    assert monitor.update(0.0, 0.074, 1.5) is GraspVerdict.HELD
    # the arm's start shakes the reading for a tenth of a second
    assert monitor.update(0.1, 0.074, -2.0) is GraspVerdict.HELD
    assert monitor.update(0.15, 0.074, 0.2) is GraspVerdict.HELD
    assert monitor.update(0.2, 0.074, 1.4) is GraspVerdict.HELD
    assert monitor.low_since is None
    # the weight leaves the wrist and stays away
    assert monitor.update(1.0, 0.074, 0.1) is GraspVerdict.HELD
    assert monitor.update(1.0 + SLIP_PERSIST_S / 2, 0.074, 0.1) is GraspVerdict.HELD
    assert monitor.update(1.0 + SLIP_PERSIST_S, 0.074, 0.1) is GraspVerdict.SLIPPED


def test_carrying_while_the_arm_moves_only_the_width_counts() -> None:
    monitor = HoldMonitor(weight=1.45)
    for k in range(10):  # the hand's inertia in a fold reads as a lost weight for half a second
        assert monitor.update(0.1 * k, 0.074, 0.2, arm_still=False) is GraspVerdict.HELD
    assert monitor.update(1.0, 0.002, 0.2, arm_still=False) is GraspVerdict.SLIPPED


def test_carrying_fingers_that_close_slipped_at_once() -> None:
    assert HoldMonitor(weight=1.45).update(0.0, 0.002, 1.45) is GraspVerdict.SLIPPED


def test_released_when_the_weight_left_the_wrist() -> None:
    monitor = HoldMonitor(weight=1.45)
    assert not monitor.released(1.4)
    assert monitor.released(0.1)


def test_the_grip_grows_with_the_weight_measured_on_lift() -> None:
    apple, can, pitcher = (grip_force_for_weight(w) for w in (1.47, 3.43, 9.8))
    assert apple == GRIP_MIN_N  # light: the least steady squeeze
    assert apple < can < pitcher < GRIP_MAX_N
    # two pads of friction 0.5 at the pitcher's squeeze hold twice its weight, accelerated by 2 m/s^2
    assert 2 * 0.5 * pitcher == pytest.approx(2.0 * 9.8 * (1 + 2.0 / 9.81))
    assert grip_force_for_weight(30.0) == GRIP_MAX_N  # beyond the gripper: its limit
    assert grip_force_for_weight(-0.5) == GRIP_MIN_N  # a noisy near-zero reading


def test_fingers_closing_in_on_a_held_object_are_a_creep_before_the_drop() -> None:
    # a sphere held below its equator: the width sinks ~1 mm per 2 s while the weight stays on the wrist
    monitor = HoldMonitor(weight=1.47, width=0.0728)
    trace = [(0.0, 0.0728), (2.0, 0.0722), (4.0, 0.0715), (6.0, 0.0706), (8.0, 0.0695)]
    seen = [(t, monitor.creeping(w), monitor.update(t, w, 1.47)) for t, w in trace]
    assert all(verdict is GraspVerdict.HELD for _, _, verdict in seen)  # the load alone sees nothing
    assert [t for t, creeping, _ in seen if creeping] == [8.0]
    assert monitor.creep(0.0728 - CREEP_M / 2) == pytest.approx(CREEP_M / 2)
    assert monitor.creep(0.080) == 0.0  # opening wider is no creep
    assert not HoldMonitor(weight=1.47).creeping(0.02)  # no width at lift: nothing to compare
