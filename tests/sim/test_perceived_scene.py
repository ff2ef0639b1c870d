"""The perceived_scene realism step: arm and base checks against the robot's own maps, not the true world.

The robot starts with the open hand around the apple on the table (tests/sim/conftest.py's grasp
world). It looks at the table; then its current configuration is free, the hand pushed into the table
it saw is blocked (occupied), the hand swung where the head never looked is blocked (unknown), and the
base driven into the table is blocked by its laser map. Its own model of a held object moves with the
palm. With the step off, the checker is the true-scene copy, as before.
"""

from __future__ import annotations

import numpy as np
import pytest

from capermoma_bt.robot.interface import HELD_OBJECT, AttachedCloud
from capermoma_bt.robot.sensing import parse_sensing
from capermoma_bt.sim.collision import CollisionCheck
from capermoma_bt.sim.perceived_scene import PerceivedCheck
from capermoma_bt.sim.session import open_session


@pytest.fixture
def looked(grasp_world):
    with open_session(grasp_world, seed=3, camera_size=(160, 120), sensing=parse_sensing("perceived_scene")) as sim:
        r = sim.robot
        for pan in (-0.5, 0.0, 0.5):
            r.command_joints({"head_pan_joint": pan, "head_tilt_joint": -0.6})
            sim.run_until(lambda: not r.joints_moving(), timeout=3.0)
            r.camera_frame()
            r.laser_scan()
        yield sim


def test_checks_run_against_what_the_robot_saw(looked):
    check = looked.robot.collision_checker()
    assert isinstance(check, PerceivedCheck)
    assert check({})  # where the robot is now is free
    assert not check({"arm_lift_joint": 0.0})  # the hand down into the table top it saw
    assert any("occupied" in c[1] for c in check.last_contacts)
    assert check({"arm_lift_joint": 0.5})  # the hand up through space it saw free
    assert not check({"arm_flex_joint": 0.0, "arm_roll_joint": 0.0, "arm_lift_joint": 0.3})  # never looked there
    assert "unknown" in check.last_contacts[0][1] and "hand_palm_link" in check.last_contacts[0][0]
    assert not check({"odom_x_joint": 0.45})  # the base into the table's legs: its laser map
    assert ("base", "laser map (occupied cells)") in check.last_contacts


def test_the_held_object_is_the_robots_own_cloud_on_the_palm(looked):
    r = looked.robot
    T_palm = r.link_pose("hand_palm_link")
    # an "object" reaching 15-45 cm below the palm (through the table: the robot is told it holds it,
    # so where it is now counts as free); raised with the arm, its lower part meets the table top
    palm_down = T_palm[:3, :3].T @ np.array([0.0, 0.0, -1.0])  # the map's down in the palm frame
    cloud = np.array([palm_down * d for d in np.arange(0.15, 0.45, 0.01)])
    check = r.collision_checker(attached_body=AttachedCloud(cloud))
    assert check({})
    assert not check({"arm_lift_joint": 0.5})
    assert any("held object" in c[0] for c in check.last_contacts)
    assert r.collision_checker(attached_body=None)({"arm_lift_joint": 0.5})  # the hand alone: free
    with pytest.raises(ValueError, match="AttachedCloud"):
        r.collision_checker(attached_body=HELD_OBJECT)


def test_without_the_step_the_checker_is_the_true_scene_copy(grasp_world):
    with open_session(
        grasp_world, seed=3, camera_size=(80, 60), depth_noise=False, sensing=parse_sensing("ideal")
    ) as sim:
        check = sim.robot.collision_checker()
        assert isinstance(check, CollisionCheck)
        assert check({})
        assert not check({"arm_lift_joint": 0.0})  # the true table, never seen


def test_where_the_base_stands_now_is_free_whatever_the_laser_map_says(looked):
    # a scan's noise at the edge of a table the base stands close to marks a cell under its footprint
    # occupied: the present configuration stays free (else every plan from here fails); a cell the
    # footprint does not cover now still blocks a base pose over it
    r = looked.robot
    scene = r._checks.perceived()
    pose = r.base_pose()
    under, behind = scene.laser.world_to_cell(np.array([[pose.x + 0.1, pose.y], [pose.x - 0.6, pose.y]]))
    scene.laser._laser[under[0], under[1]] = 5.0  # strong occupied evidence
    scene.laser._laser[behind[0], behind[1]] = 5.0
    check = r.collision_checker()
    assert check({})
    assert check({"arm_lift_joint": 0.5})
    assert not check({"odom_x_joint": pose.x - 0.6})
    assert ("base", "laser map (occupied cells)") in check.last_contacts
