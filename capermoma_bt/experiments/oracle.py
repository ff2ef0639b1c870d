"""An oracle's lower bound on a trial's time: a robot that knows where the target is from the start.

The oracle needs no exploration, no mapping and no computing. It drives the shortest collision-free
path from its start to the best base pose near the target, as fast as the real HSR's base allows,
turns to that pose's heading, and moves the arm in the least time the joint velocity limits allow
from the stow pose to the grasp, then lifts. Our trial's total over this bound says how much of the
time went to not knowing the world; the issue's target is a ratio of at most 1.5.

Timing model (all limits from :mod:`capermoma_bt.robot.hsrb_model`):

* **Translation**: one trapezoidal velocity profile over the whole path length, from rest to rest,
  at ``BASE_MAX_VEL_XY`` (0.3 m/s) and ``BASE_MAX_ACC_XY`` (3.0 m/s^2). The omnidirectional base does
  not have to stop at the path's corners, so one profile is a lower bound.
* **Rotation**: the smallest angle between start and goal headings, with a trapezoidal profile at
  ``BASE_MAX_VEL_THETA`` (1.5 rad/s) and ``BASE_MAX_ACC_THETA`` (15 rad/s^2), *added* to the
  translation (as the HSR's navigation turns and drives in turn). ``rotate_while_driving=True`` takes
  the maximum of the two instead: the strict bound of an omnidirectional base.
* **Arm**: all joints move at once, each at most at its velocity limit, so the motion takes as long as
  the slowest joint: ``max_j |q_to[j] - q_from[j]| / v_j`` (no acceleration limits are known for the
  joints, so none are assumed: a lower bound). ``torso_lift_joint`` follows ``arm_lift_joint`` at half
  its travel and is checked against its own limit too.
* **Lift**: ``arm_lift_joint`` raising the object by ``lift_m`` at its velocity limit.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, cast

import numpy as np

from capermoma_bt.geometry import wrap_angle
from capermoma_bt.grasping.candidates import GraspCandidate
from capermoma_bt.lazy_modules import lazy_module
from capermoma_bt.mapping.occupancy import inflate_mask
from capermoma_bt.planning import navigation
from capermoma_bt.reachability import default_map
from capermoma_bt.reachability.placement import place_base
from capermoma_bt.robot import hsrb_model

cv2 = lazy_module("cv2")


def trapezoid_time(distance: float, v_max: float, a_max: float) -> float:
    """Least time to cover ``distance`` from rest to rest with speed <= v_max and |acceleration| <= a_max.

    A trapezoidal profile; a triangular one when the distance is too short to reach ``v_max``
    (``distance < v_max**2 / a_max``).
    """
    if distance < 0 or v_max <= 0 or a_max <= 0:
        raise ValueError("distance must be >= 0 and the limits positive")
    if distance == 0:
        return 0.0
    if distance >= v_max * v_max / a_max:
        return distance / v_max + v_max / a_max
    return 2.0 * math.sqrt(distance / a_max)


def base_motion_time(path_length: float, rotation_rad: float, *, rotate_while_driving: bool = False) -> float:
    """Time of the base for a path of ``path_length`` metres and a heading change of ``rotation_rad``."""
    drive = trapezoid_time(path_length, hsrb_model.BASE_MAX_VEL_XY, hsrb_model.BASE_MAX_ACC_XY)
    turn = trapezoid_time(abs(wrap_angle(rotation_rad)), hsrb_model.BASE_MAX_VEL_THETA, hsrb_model.BASE_MAX_ACC_THETA)
    return max(drive, turn) if rotate_while_driving else drive + turn


def arm_motion_time(
    q_from: Mapping[str, float], q_to: Mapping[str, float], joints: Sequence[hsrb_model.JointSpec] = hsrb_model.JOINTS
) -> float:
    """Least time for a joint-space motion, all joints together, each at its velocity limit.

    Joints named in only one of the two configurations are taken as not moving; when ``arm_lift_joint``
    moves and ``torso_lift_joint`` is not given, the torso's mimic motion (half the lift's) is included.

    Raises:
        KeyError: a joint name that is not in ``joints``.
        ValueError: a moving joint without a positive velocity limit.
    """
    specs = {j.name: j for j in joints}
    deltas = {name: abs(q_to[name] - q_from[name]) for name in set(q_from) & set(q_to)}
    if "arm_lift_joint" in deltas and "torso_lift_joint" not in deltas and "torso_lift_joint" in specs:
        deltas["torso_lift_joint"] = hsrb_model.TORSO_RATIO * deltas["arm_lift_joint"]
    slowest = 0.0
    for name, delta in deltas.items():
        spec = specs[name]
        if delta == 0.0:
            continue
        if spec.velocity <= 0:
            raise ValueError(f"joint {name} has no velocity limit")
        slowest = max(slowest, delta / spec.velocity)
    return slowest


def lift_time(lift_m: float) -> float:
    """Time to raise the arm by ``lift_m`` metres with ``arm_lift_joint`` at its velocity limit."""
    return arm_motion_time({"arm_lift_joint": 0.0}, {"arm_lift_joint": lift_m})


@dataclass(frozen=True)
class OracleCandidate:
    """A base pose from which the target can be grasped, and the arm configuration of that grasp.

    Attributes:
        base_pose: (x, y, theta) in the map frame.
        grasp_q: joint name -> position of the grasp (arm joints; head and base joints ignored).
    """

    base_pose: tuple[float, float, float]
    grasp_q: Mapping[str, float]


@dataclass(frozen=True)
class OracleBound:
    """The oracle's time for a trial and its parts (seconds), with the candidate it chose."""

    total_s: float
    base_s: float
    arm_s: float
    lift_s: float
    path_length_m: float
    rotation_rad: float
    candidate: OracleCandidate

    def to_metrics(self) -> dict[str, Any]:
        """The result metrics a trial records (``oracle_lower_bound_s`` is what the report uses)."""
        return {
            "oracle_lower_bound_s": self.total_s,
            "oracle_base_s": self.base_s,
            "oracle_arm_s": self.arm_s,
            "oracle_lift_s": self.lift_s,
            "oracle_path_length_m": self.path_length_m,
        }


#: The planner's signature: plan_path(blocked, resolution, origin_xy, start_xy, goal_xy) -> Path2D | None,
#: where Path2D has ``.points`` (N, 2) and ``.length`` (metres).
PlanPath = Callable[[np.ndarray, float, tuple[float, float], tuple[float, float], tuple[float, float]], Any]


def oracle_lower_bound(
    *,
    blocked: np.ndarray,
    resolution: float,
    origin_xy: tuple[float, float],
    start_pose: tuple[float, float, float],
    candidates: Sequence[OracleCandidate],
    stow_q: Mapping[str, float],
    lift_m: float = 0.05,
    rotate_while_driving: bool = False,
    plan_path: PlanPath | None = None,
) -> OracleBound | None:
    """The least time of a robot that knows the target's pose, over the candidate grasp base poses.

    Args:
        blocked: the ground-truth occupancy grid (rows = y, columns = x; True where the base, inflated by
            its radius, cannot stand), as the planner expects it.
        resolution: metres per cell.
        origin_xy: map coordinates of cell (0, 0).
        start_pose: the robot's start (x, y, theta).
        candidates: base poses near the target with their grasp configurations (for instance the
            reachability skill's best candidates, computed from the true object pose).
        stow_q: the arm's configuration at the start (the stow pose).
        lift_m: how far the object is lifted after the grasp (the success criterion's 5 cm).
        rotate_while_driving: see the module's timing model.
        plan_path: the path planner; default ``capermoma_bt.planning.navigation.plan_path``.

    Returns:
        The bound for the fastest candidate, or None when no candidate can be reached.
    """
    planner = plan_path or navigation.plan_path
    best: OracleBound | None = None
    lift_s = lift_time(lift_m)
    for candidate in candidates:
        gx, gy, gtheta = candidate.base_pose
        path = planner(blocked, resolution, origin_xy, (start_pose[0], start_pose[1]), (gx, gy))
        if path is None:
            continue
        rotation = wrap_angle(gtheta - start_pose[2])
        length = float(path.length() if callable(path.length) else path.length)
        base_s = base_motion_time(length, rotation, rotate_while_driving=rotate_while_driving)
        arm_s = arm_motion_time(stow_q, candidate.grasp_q)
        bound = OracleBound(base_s + arm_s + lift_s, base_s, arm_s, lift_s, length, rotation, candidate)
        if best is None or bound.total_s < best.total_s:
            best = bound
    return best


def ground_truth_grid(spec, resolution: float = 0.05, margin: float = 1.0):
    """The world file's walls and tables rasterised: (occupied (H, W) bool, origin (x0, y0))."""
    xmin, ymin, xmax, ymax = spec.bounds()
    x0, y0 = xmin - margin, ymin - margin
    w = int(math.ceil((xmax - xmin + 2 * margin) / resolution))
    h = int(math.ceil((ymax - ymin + 2 * margin) / resolution))
    img = np.zeros((h, w), np.uint8)

    def fill(corners: np.ndarray) -> None:
        px = np.round((corners - [x0, y0]) / resolution).astype(np.int32)
        cv2.fillPoly(img, [px.reshape(-1, 1, 2)], 1)

    for wall in spec.walls:
        for a, b in wall.segments():
            d = b - a
            n = np.array([-d[1], d[0]]) / max(np.linalg.norm(d), 1e-9) * wall.thickness / 2
            fill(np.array([a + n, b + n, b - n, a - n]))
    for table in spec.tables:
        hx, hy = table.size[0] / 2, table.size[1] / 2
        corners = np.array([table.to_world(c) for c in ((-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy))])
        fill(corners)
    return img.astype(bool), (x0, y0)


def oracle_bound_for(session) -> dict[str, Any]:
    """The oracle's time for this trial: it knows the target's true pose from the start.

    Its grasp candidates are top and side grasps at the target's true position; the reachability
    map places the base for them on the true map; the path is planned on the true map inflated by
    the robot radius, driven at the base limits (turning while driving), and the arm moves
    at its joint limits from the start posture to the grasp, then lifts 5 cm.
    """
    spec = session.world.spec
    occupied, origin = ground_truth_grid(spec)
    gt = session.world.ground_truth
    target, _ = gt.target_start_pose()
    target = np.asarray(target, float)
    grasps = []
    for k in range(8):  # top grasps, closing axis turned in 45 degree steps
        yaw = k * math.pi / 4
        pose = np.eye(4)
        closing = np.array([math.cos(yaw), math.sin(yaw), 0.0])
        approach = np.array([0.0, 0.0, -1.0])
        pose[:3, 1], pose[:3, 2] = closing, approach
        pose[:3, 0] = np.cross(closing, approach)
        pose[:3, 3] = target + np.array([0, 0, 0.06])
        grasps.append(GraspCandidate(pose, 0.08, 1.0, approach, 1.0, {}))
    for k in range(8):  # side grasps from eight directions
        yaw = k * math.pi / 4
        approach = np.array([math.cos(yaw), math.sin(yaw), 0.0])
        closing = np.array([-math.sin(yaw), math.cos(yaw), 0.0])
        pose = np.eye(4)
        pose[:3, 1], pose[:3, 2] = closing, approach
        pose[:3, 0] = np.cross(closing, approach)
        pose[:3, 3] = target - 0.06 * approach
        grasps.append(GraspCandidate(pose, 0.08, 1.0, approach, 1.0, {}))
    start = session.world.resolved.start
    placement = place_base(
        grasps, default_map(), occupied, 0.05, origin, (start[0], start[1]), target_xyz=cast("Sequence[float]", target)
    )  # an array indexes as a sequence
    ranked = list(placement.ranked) or ([placement.best] if placement.best is not None else [])
    if not ranked:
        return {"oracle_error": f"no placement: {placement.reason}"}
    # the robot's radius is the hard limit (the inflation is a preference): a lower bound uses that
    blocked = inflate_mask(occupied, hsrb_model.NAV_ROBOT_RADIUS + 0.02, 0.05)
    candidates = [OracleCandidate((c.base.x, c.base.y, c.base.theta), c.arm_seed) for c in ranked[:5]]
    stow = {j: v for j, v in session.robot.joint_positions().items() if j in hsrb_model.ARM_JOINTS}
    bound = oracle_lower_bound(
        blocked=blocked,
        resolution=0.05,
        origin_xy=origin,
        start_pose=tuple(start),
        candidates=candidates,
        stow_q=stow,
        lift_m=0.05,
        rotate_while_driving=True,
    )
    if bound is None:
        return {"oracle_error": "no candidate base pose is reachable on the true map"}
    return {k: round(v, 3) if isinstance(v, float) else v for k, v in bound.to_metrics().items()}
