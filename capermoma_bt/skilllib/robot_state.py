"""Small readings of the robot and the map that several skills make."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from capermoma_bt.grasping.grasp_state import EMPTY_WIDTH
from capermoma_bt.mapping.costfield import distance_field
from capermoma_bt.planning.execution import TIGHT_CLEARANCE, BaseDriver
from capermoma_bt.planning.head import solve_head
from capermoma_bt.planning.navigator import NavStep
from capermoma_bt.reachability import PlacementResult, place_base
from capermoma_bt.robot import hsrb_model
from capermoma_bt.skilllib.services import kinematics, reachability_map

__all__ = [
    "EMPTY_WIDTH",
    "PLACEMENT_FOOTPRINT",
    "base_path_field",
    "drive",
    "holding",
    "look_at",
    "rank_base_placements",
]

#: Radius of the footprint checked for a base placement (body radius + margin, m): larger than the
#: tight grid's, so that a chosen placement is always free on it.
PLACEMENT_FOOTPRINT = hsrb_model.BASE_RADIUS + 0.045


def holding(state: Any) -> bool:
    """Both fingers touch something and they did not close onto each other (a gripper state's contact ids).

    The simulator's contacts: with ``--sensing grasp_sensing`` use :mod:`capermoma_bt.skilllib.grasp_sensing`.
    """
    return bool(state.both_fingers_in_contact) and state.width > EMPTY_WIDTH


def look_at(skill: Any, xyz: Sequence[float]) -> None:
    """Turn the head so that the camera looks at the map point ``xyz``."""
    robot = skill.robot
    q = robot.joint_positions()
    pan, tilt = solve_head(
        np.asarray(xyz, float),
        robot.base_pose(),
        q["arm_lift_joint"],
        current=(q["head_pan_joint"], q["head_tilt_joint"]),
        kin=kinematics(skill),
    )
    robot.command_joints({"head_pan_joint": pan, "head_tilt_joint": tilt})


def base_path_field(model: Any, robot_xy: Sequence[float]) -> np.ndarray:
    """Path length (m) from the robot to every cell its body (plus the tight clearance) can reach.

    A base placement must be where the robot can drive, not merely a free disc: behind a wall, in
    the unknown beyond a table that stands against one, or inside a corner a turned table closes,
    a disc may be free while no path leads there (``inf`` in the field).
    """
    passable = ~model.grid.plan_blocked(hsrb_model.BASE_RADIUS + TIGHT_CLEARANCE, 0.0, False)
    return distance_field(
        passable, model.grid.world_to_cell(np.asarray(robot_xy, float)[:2]), model.resolution, start_search_m=0.8
    )


def rank_base_placements(
    skill: Any, model: Any, candidates: Sequence[Any], *, target_xyz: Any, **limits: Any
) -> PlacementResult:
    """Base poses from which the arm reaches ``candidates`` (grasps or palm poses), best first.

    The run's reachability map on the world model's occupied grid, from where the robot stands, with
    the placement footprint and the path field (every ranked pose can be driven to).

    Args:
        skill: the skill asking (its robot and services).
        model: the world model (its occupancy grid).
        candidates: the hand poses to reach (:class:`~capermoma_bt.grasping.GraspCandidate`).
        target_xyz: the point the placements are around (map frame).
        limits: further options of :func:`~capermoma_bt.reachability.place_base` (``max_dist``,
            ``max_ranked`` ...).
    """
    pose = skill.robot.base_pose()
    return place_base(
        candidates,
        reachability_map(skill),
        model.grid.occupied(),
        model.resolution,
        model.origin,
        (pose.x, pose.y),
        target_xyz=target_xyz,
        footprint_radius=PLACEMENT_FOOTPRINT,
        distance_field=base_path_field(model, (pose.x, pose.y)),
        **limits,
    )


def drive(skill: Any, driver: BaseDriver, model: Any) -> NavStep:
    """One tick of ``driver`` on the world model's planning grids (the navigation one and the hard one)."""
    return driver.tick(
        skill.now(), model.blocked(), model.resolution, model.origin, blocked_hard=model.blocked(hard=True)
    )
