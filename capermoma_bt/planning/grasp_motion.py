"""Planning the arm's way to a grasp and to a put-down: whole-body IK, a straight last leg, a collision-free path.

:func:`plan_grasp_motion` tries a grasp and its flipped twin: pre-grasp IK (the base may move a
little), the straight approach along the palm's +z, collision checks, and an OMPL path to the
pre-grasp. :func:`plan_place_motion` does the same for a put-down (pre-place above the place pose,
straight down). :func:`plan_carry_fold` folds the arm for carrying an object. Every random seed is
drawn from the caller's generator, in a fixed order, so a seed fixes the plan.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from capermoma_bt.grasping.candidates import GraspCandidate
from capermoma_bt.planning.arm_motion import cartesian_approach, plan_joint_path
from capermoma_bt.planning.execution import ARM, BASE, unwrap_heading
from capermoma_bt.planning.ik import solve_ik
from capermoma_bt.planning.postures import STOW_POSE, carry_posture
from capermoma_bt.robot.interface import Pose2D

Config = dict[str, float]
Checker = Callable[[Mapping[str, float]], bool]
#: The failure reasons of :func:`plan_grasp_motion`, least to most advanced.
GRASP_MOTION_FAILURES = ("ik_failed", "collision", "plan_failed")


@dataclass(frozen=True)
class GraspMotion:
    """A planned grasp motion: the joint path to the pre-grasp, then the straight approach."""

    grasp: GraspCandidate  # the candidate planned (the input or its flipped twin)
    path: list[Config]  # to the pre-grasp configuration
    approach: list[Config]  # pre-grasp to grasp, straight along the palm's +z
    base_moved: float  # the largest change of a base joint (m or rad)


@dataclass(frozen=True)
class MotionFailure:
    """Why no motion was found: ``reason`` is one word (e.g. ``ik_failed``), ``detail`` says more."""

    reason: str
    detail: str


def _contacts(check: Any) -> str:
    """What the collision checker found last, when it says (the simulator's checker does)."""
    hits = check.last_contacts() if hasattr(check, "last_contacts") else None
    return ", ".join(f"{a}-{b}" for a, b in hits[:3]) if hits else "contacts not reported"


def _seed(rng: np.random.Generator) -> int:
    return int(rng.integers(1 << 30))


def plan_grasp_motion(
    kin: Any,
    q_now: Mapping[str, float],
    base_pose: Pose2D,
    grasp: GraspCandidate,
    check: Checker,
    rng: np.random.Generator,
    *,
    arm_seed: Mapping[str, float] | None = None,
    pregrasp_distance: float = 0.10,
    base_motion: float = 0.12,
    plan_time: float = 1.0,
    veto_plan: Callable[[], bool] | None = None,
) -> GraspMotion | MotionFailure:
    """The motion to ``grasp`` or its flipped twin, whichever plans first; else the most advanced failure.

    Args:
        kin: the kinematics (:class:`~capermoma_bt.planning.kinematics.HsrKinematics`).
        q_now: the present whole-body configuration (base joints included).
        base_pose: where the base stands (the IK's base bounds are around it).
        grasp: the candidate (map frame).
        check: the collision checker of whole-body configurations.
        rng: draws the IK's and the planner's seeds.
        arm_seed: arm joints to start the IK from.
        pregrasp_distance: the pre-grasp's offset back along the approach, m.
        base_motion: how far the IK may move the base, m (0: arm only); the heading 3 times that, rad.
        plan_time: OMPL's budget for the path, s of compute.
        veto_plan: asked after each planner call (its draws made); True drops the path found, as if the
            planner had failed (fault injection's ``planner_fail``, docs/faults.md). None: never.
    """
    seed_arm = dict(arm_seed or {})
    dist = pregrasp_distance
    b = max(base_motion, 0.0)
    pose = base_pose
    reasons: list[str] = []
    for g in (grasp, grasp.flipped()):
        q0 = dict(q_now)
        q0.update({k: v for k, v in seed_arm.items() if k in ARM})
        use_base = b > 0.0
        bounds = ((pose.x - b, pose.x + b), (pose.y - b, pose.y + b), (pose.theta - 3 * b, pose.theta + 3 * b))
        ik = solve_ik(
            kin,
            g.pregrasp_pose(dist),
            q0=q0,
            use_base=use_base,
            base_bounds=bounds if use_base else None,
            seed=_seed(rng),
            restarts=6,
        )
        if ik.success:
            unwrap_heading(ik.q, q_now)
        if not ik.success:
            reasons.append(
                f"ik_failed: no pre-grasp IK ({ik.pos_err * 100:.1f} cm, {math.degrees(ik.rot_err):.0f} deg off)"
            )
            continue
        approach = cartesian_approach(kin, ik.q, 1.0, dist, steps=10, use_base=use_base)
        if approach is None:
            reasons.append("ik_failed: the straight approach has no IK")
            continue
        if not check(ik.q):
            reasons.append(f"collision: the pre-grasp configuration collides ({_contacts(check)})")
            continue
        # the last centimetres put the open fingers around the object: its perceived surface may be off by
        # that much, so only the way there is checked against it
        if not all(check(q) for q in approach[:-3]):
            reasons.append(f"collision: the approach collides ({_contacts(check)})")
            continue
        moved = max(abs(ik.q[n] - q_now[n]) for n in BASE)
        joints = list(ARM) + (list(BASE) if moved > 0.005 else [])
        path = plan_joint_path(kin, q_now, ik.q, joints, check, time_limit=plan_time, seed=_seed(rng))
        if veto_plan is not None and veto_plan():
            path = None
        if path is None:
            reasons.append("plan_failed: no collision-free path to the pre-grasp")
            continue
        return GraspMotion(grasp=g, path=path, approach=approach, base_moved=moved)
    # the most advanced failure is the one to report (a collision says more than an IK failure)
    order = {name: i for i, name in enumerate(GRASP_MOTION_FAILURES)}
    worst = max(reasons, key=lambda r: order[r.split(":")[0]]).split(":")[0]
    return MotionFailure(worst, "; ".join(r[len(worst) + 2 :] if r.startswith(worst + ":") else r for r in reasons))


@dataclass(frozen=True)
class PlaceMotion:
    """A planned put-down: the joint path to the pre-place configuration, then straight down."""

    path: list[Config]
    descend: list[Config]


def plan_place_motion(
    kin: Any,
    q_now: Mapping[str, float],
    base_pose: Pose2D,
    palm_pose: np.ndarray,
    check: Checker,
    rng: np.random.Generator,
    *,
    arm_seed: Mapping[str, float] | None = None,
    preplace_height: float = 0.06,
) -> PlaceMotion | MotionFailure:
    """The motion that brings the palm ``preplace_height`` above ``palm_pose`` and then straight down to it.

    The IK may move the base 0.1 m and 0.3 rad from ``base_pose``. A failure's ``reason`` is
    ``place_motion``; its ``detail`` says which step failed.
    """
    pre = np.array(palm_pose, float).copy()
    pre[2, 3] += preplace_height
    pose = base_pose
    b = 0.1
    q0 = {**q_now, **{k: v for k, v in (arm_seed or {}).items() if k in ARM}}
    ik = solve_ik(
        kin,
        pre,
        q0=q0,
        use_base=True,
        base_bounds=((pose.x - b, pose.x + b), (pose.y - b, pose.y + b), (pose.theta - 0.3, pose.theta + 0.3)),
        seed=_seed(rng),
        restarts=6,
    )
    if not ik.success:
        return MotionFailure("place_motion", "no pre-place IK")
    unwrap_heading(ik.q, q_now)
    down = cartesian_approach(kin, ik.q, (0.0, 0.0, -1.0), preplace_height, steps=6, direction_frame="map")
    if down is None:
        return MotionFailure("place_motion", "no IK for the put-down")
    if not check(q_now):  # nothing plans from here (the head, turned down, in the carried hand's way?)
        return MotionFailure("place_motion", f"the arm's present configuration collides ({_contacts(check)})")
    if not check(ik.q):
        return MotionFailure("place_motion", "the pre-place configuration collides")
    moved = max(abs(ik.q[n] - q_now[n]) for n in BASE)
    joints = list(ARM) + (list(BASE) if moved > 0.005 else [])
    path = plan_joint_path(kin, q_now, ik.q, joints, check, time_limit=1.0, seed=_seed(rng))
    if path is None:
        return MotionFailure("place_motion", "no collision-free path to the pre-place pose")
    return PlaceMotion(path=path, descend=down)


def plan_carry_fold(
    kin: Any,
    q_now: Mapping[str, float],
    check: Checker,
    rng: np.random.Generator,
    lifts: Sequence[float] = (0.0, 0.1, 0.2),
) -> list[Config] | None:
    """A collision-free path that folds the arm into the carry posture, at the lowest lift that plans; or None."""
    for lift in lifts:
        goal = carry_posture(kin, q_now, lift)
        if not check(goal):
            continue
        path = plan_joint_path(kin, dict(q_now), goal, ARM, check, time_limit=1.0, seed=_seed(rng))
        if path is not None:
            return path
    return None


def stow_goal(q_now: Mapping[str, float], lift: float | None = None) -> Config:
    """The stow posture from ``q_now`` (other joints as they are), the lift at ``lift`` (default: as it is)."""
    return {**q_now, **STOW_POSE, "arm_lift_joint": q_now["arm_lift_joint"] if lift is None else lift}
