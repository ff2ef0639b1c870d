"""Joint-space planning around a forbidden box, timing at the velocity limits, straight moves."""

from __future__ import annotations

import numpy as np
import pytest

from capermoma_bt.planning.arm_motion import cartesian_approach, plan_joint_path, sample_trajectory, time_parameterize
from capermoma_bt.planning.kinematics import HsrKinematics
from capermoma_bt.robot import hsrb_model

BOX_LO = np.array([0.5, -0.2, 0.5])
BOX_HI = np.array([0.8, 0.3, 0.62])
LINKS = ("hand_palm_link", "wrist_roll_link", "arm_roll_link")
START = {"arm_lift_joint": 0.05, "arm_flex_joint": -1.57, "wrist_flex_joint": 0.0}
GOAL = {"arm_lift_joint": 0.45, "arm_flex_joint": -1.57, "wrist_flex_joint": 0.0}


def _validity(kin: HsrKinematics):
    def is_valid(q) -> bool:
        poses = kin.fk_frames(q, LINKS)
        return not any(bool(np.all(p[:3, 3] > BOX_LO) and np.all(p[:3, 3] < BOX_HI)) for p in poses.values())

    return is_valid


def test_plan_around_a_box_is_valid_densely(kin: HsrKinematics) -> None:
    is_valid = _validity(kin)
    # the straight lift would drive the palm (x 0.63 m) through the box
    assert not all(is_valid({**START, "arm_lift_joint": z}) for z in np.linspace(0.05, 0.45, 41))
    path = plan_joint_path(kin, START, GOAL, list(hsrb_model.ARM_JOINTS), is_valid, seed=0)
    assert path is not None and len(path) >= 3
    assert path[0] == pytest.approx({**path[0], **START})
    assert {j: path[-1][j] for j in GOAL} == pytest.approx(GOAL)
    for a, b in zip(path[:-1], path[1:], strict=True):
        for u in np.linspace(0.0, 1.0, 60):
            q = {n: a[n] + u * (b[n] - a[n]) for n in a}
            assert is_valid(q)
            assert q["torso_lift_joint"] == pytest.approx(0.5 * q["arm_lift_joint"])
    assert plan_joint_path(kin, START, GOAL, list(hsrb_model.ARM_JOINTS), is_valid, seed=0) == path


def test_invalid_goal_or_start_gives_none(kin: HsrKinematics) -> None:
    is_valid = _validity(kin)
    inside = {"arm_lift_joint": 0.2, "arm_flex_joint": -1.57}  # palm at z 0.52, x 0.63: in the box
    assert not is_valid(inside)
    assert plan_joint_path(kin, START, inside, list(hsrb_model.ARM_JOINTS), is_valid) is None
    assert plan_joint_path(kin, inside, START, list(hsrb_model.ARM_JOINTS), is_valid) is None


def test_free_straight_line_is_two_waypoints(kin: HsrKinematics) -> None:
    path = plan_joint_path(kin, START, GOAL, list(hsrb_model.ARM_JOINTS), lambda q: True)
    assert path is not None and len(path) == 2


def test_time_parameterize_at_velocity_limits() -> None:
    path = [
        {"arm_lift_joint": 0.0, "arm_flex_joint": 0.0},
        {"arm_lift_joint": 0.4, "arm_flex_joint": -0.6},  # lift 2.0 s, flex 0.5 s
        {"arm_lift_joint": 0.4, "arm_flex_joint": -1.8},
    ]  # flex 1.0 s
    timed = time_parameterize(path)
    assert [t for t, _ in timed] == pytest.approx([0.0, 2.0, 3.0])
    # never faster than any joint's limit
    limits = {j.name: j.velocity for j in hsrb_model.JOINTS}
    for (t0, a), (t1, b) in zip(timed[:-1], timed[1:], strict=True):
        for n in a:
            assert abs(b[n] - a[n]) <= limits[n] * (t1 - t0) + 1e-12
    with_acc = time_parameterize(path, acceleration_limits={"arm_lift_joint": 1.0, "arm_flex_joint": 2.0})
    assert with_acc[1][0] == pytest.approx(0.4 / 0.2 + 0.2 / 1.0)
    assert sample_trajectory(timed, 1.0)["arm_lift_joint"] == pytest.approx(0.2)
    assert sample_trajectory(timed, 10.0) == timed[-1][1]


def test_cartesian_approach_moves_straight_along_palm_z(kin: HsrKinematics) -> None:
    q0 = {"arm_lift_joint": 0.3, "arm_flex_joint": -1.2, "wrist_flex_joint": -0.4, "odom_t_joint": 0.3}
    start = kin.fk(q0, "hand_palm_link")
    waypoints = cartesian_approach(kin, q0, 1.0, 0.08, 8)
    assert waypoints is not None and len(waypoints) == 9
    for k, q in enumerate(waypoints):
        pose = kin.fk(q, "hand_palm_link")
        expected = start[:3, 3] + start[:3, 2] * 0.08 * k / 8
        assert np.linalg.norm(pose[:3, 3] - expected) < 0.0025
        assert np.linalg.norm(pose[:3, :3] - start[:3, :3]) < 0.03
    lift = cartesian_approach(kin, q0, (0.0, 0.0, 1.0), 0.05, 5, direction_frame="map", use_base=False)
    assert lift is not None
    assert kin.fk(lift[-1], "hand_palm_link")[2, 3] == pytest.approx(start[2, 3] + 0.05, abs=0.0025)
    assert {j: lift[-1][j] for j in hsrb_model.BASE_JOINTS} == pytest.approx(
        {"odom_x_joint": 0.0, "odom_y_joint": 0.0, "odom_t_joint": 0.3}
    )
    assert cartesian_approach(kin, q0, 1.0, 3.0, 3, use_base=False) is None  # 3 m: out of reach


def test_a_slow_machine_gets_the_same_plan(kin: HsrKinematics, monkeypatch) -> None:
    """The planner stops on work done (validity checks), not on the clock: a checker slowed far past
    the time limit still gives the very plan of a fast one."""
    import time

    from capermoma_bt.planning import work_budget

    # The hang guard (10 x the budget of wall time, at least a minute) could end this run on a
    # starved test machine, as it must (WallClockGuard); here it is out of the way, to show that
    # the plan does not change.
    monkeypatch.setattr(work_budget, "WALL_CAP_FACTOR", 1000.0)
    monkeypatch.setattr(work_budget, "WALL_CAP_MIN_S", 3600.0)

    is_valid = _validity(kin)
    fast = plan_joint_path(kin, START, GOAL, list(hsrb_model.ARM_JOINTS), is_valid, seed=3, time_limit=0.3)

    def slow(q) -> bool:
        end = time.perf_counter() + 4e-4  # a machine several times slower
        while time.perf_counter() < end:
            pass
        return is_valid(q)

    t0 = time.perf_counter()
    slowed = plan_joint_path(kin, START, GOAL, list(hsrb_model.ARM_JOINTS), slow, seed=3, time_limit=0.3)
    assert time.perf_counter() - t0 > 0.3  # it ran past its nominal time limit ...
    assert slowed == fast  # ... and planned the same path
