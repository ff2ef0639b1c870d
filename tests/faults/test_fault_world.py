"""The faults that act in the simulator: the pads' friction and the push of the target (one small session)."""

from __future__ import annotations

import math

import numpy as np
import pybullet as p
import pytest

from capermoma_bt.faults import parse_faults
from capermoma_bt.faults.base import fault_rng
from capermoma_bt.faults.world import GripFriction, TargetNudge
from capermoma_bt.robot.interface import Pose2D
from capermoma_bt.sim.session import open_session


def make(cls, text: str, seed: int = 3):
    spec = parse_faults(text)[0]
    log: list[str] = []
    return cls(spec, fault_rng(seed, spec.name), log.append), log


@pytest.fixture(scope="module")
def session():
    with open_session("scenario1", pose=0, seed=5, camera_size=(32, 24), laser_rays=31) as sim:
        yield sim


def test_grip_friction_lowers_the_finger_links_friction(session):
    robot = session.robot
    links = [link for finger in robot.finger_links for link in finger]
    before = [p.getDynamicsInfo(robot.body, link, physicsClientId=robot.client)[1] for link in links]
    fault, log = make(GripFriction, "grip_friction:factor=0.2")
    fault.install(session)
    after = [p.getDynamicsInfo(robot.body, link, physicsClientId=robot.client)[1] for link in links]
    assert after == pytest.approx([0.2 * b for b in before]) and log
    for link, b in zip(links, before, strict=True):  # as it was, for the next test on this session
        p.changeDynamics(robot.body, link, lateralFriction=b, physicsClientId=robot.client)


def test_the_target_is_pushed_once_on_its_table_while_the_base_drives_toward_it(session):
    gt = session.world.ground_truth
    start, _ = gt.pose(gt.target_name)
    fault, log = make(TargetNudge, "target_nudge:dist=0.05:near=0.3:far=5")
    again, _ = make(TargetNudge, "target_nudge:dist=0.05:near=0.3:far=5")
    assert (fault.trigger_m, fault.heading) == (again.trigger_m, again.heading)  # the seed fixes the moment
    robot = session.robot
    base = robot.base_pose()
    d0 = math.hypot(start[0] - base.x, start[1] - base.y)
    assert d0 > fault.trigger_m, "the test wants the robot to start farther than the trigger distance"
    fault.after_step(session, session.now())
    assert not fault.done  # standing still: no push
    heading = math.atan2(start[1] - base.y, start[0] - base.x)
    goal = (start[0] - 0.7 * math.cos(heading), start[1] - 0.7 * math.sin(heading))
    robot.move_base_to(Pose2D(goal[0], goal[1], heading))
    pushed_at = None
    for _ in range(200):
        session.step(0.1)
        fault.after_step(session, session.now())
        if fault.done and pushed_at is None:
            b = robot.base_pose()
            pushed_at = math.hypot(start[0] - b.x, start[1] - b.y)
    assert fault.done and fault.count == 1 and "target pushed 5.0 cm" in log[0]
    assert pushed_at <= fault.trigger_m + 0.05
    end, _ = gt.pose(gt.target_name)
    moved = float(np.linalg.norm(end[:2] - start[:2]))
    assert moved == pytest.approx(0.05, abs=0.01)  # and it stayed where it was put
    assert end[2] == pytest.approx(start[2], abs=0.005)  # on the table top
