"""Whole-body inverse kinematics for the HSR: base x, y, yaw and the arm, damped least squares.

The task is the 6-D pose of a frame (the palm by default) in the map frame. Each iteration
solves the weighted, damped least-squares step

    dq = W^-1 J^T (J W^-1 J^T + lambda^2 I)^-1 e  (+ a null-space pull toward a comfortable posture)

with ``e`` the position error and the rotation error ``log3(R_target R^T)`` (both in the map
frame, matching the LOCAL_WORLD_ALIGNED Jacobian), scales the step to a trust radius, clamps
the joints to their limits, and adapts lambda Levenberg-Marquardt style (accept a step only if
the error went down). The torso follows the arm lift (mimic). Joint limits can trap a local
search, so a failed run restarts from configurations drawn with a seeded generator:
deterministic for a given ``seed``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from capermoma_bt.lazy_modules import lazy_module
from capermoma_bt.planning.kinematics import HsrKinematics
from capermoma_bt.robot import hsrb_model

pin = lazy_module("pinocchio")

#: A posture the arm is pulled toward in the null space: flexed, the hand in front of the body.
COMFORT_POSTURE: dict[str, float] = {
    "arm_lift_joint": 0.2,
    "arm_flex_joint": -1.0,
    "arm_roll_joint": 0.0,
    "wrist_flex_joint": -0.5,
    "wrist_roll_joint": 0.0,
}

#: Joint-space weights: moving the base costs more than moving the arm (W in the step above).
DEFAULT_WEIGHTS: dict[str, float] = {
    "odom_x_joint": 4.0,
    "odom_y_joint": 4.0,
    "odom_t_joint": 2.0,
    "arm_lift_joint": 2.0,
    "arm_flex_joint": 1.0,
    "arm_roll_joint": 1.0,
    "wrist_flex_joint": 1.0,
    "wrist_roll_joint": 1.0,
}


@dataclass(frozen=True)
class IKResult:
    """The outcome of :func:`solve_ik`.

    Attributes:
        success: both errors within tolerance.
        q: the whole configuration reached (all joints, torso = 0.5 * arm lift); the best one
            found when ``success`` is False.
        pos_err: metres; rot_err: radians (angle of the residual rotation).
        iterations: iterations used over all restarts.
    """

    success: bool
    q: dict[str, float]
    pos_err: float
    rot_err: float
    iterations: int


def pose_error(current: np.ndarray, target: np.ndarray) -> np.ndarray:
    """(6,) error, map frame: target minus current position, then log3(R_target R_current^T)."""
    e = np.empty(6)
    e[:3] = target[:3, 3] - current[:3, 3]
    e[3:] = pin.log3(target[:3, :3] @ current[:3, :3].T)
    return e


def _variables(use_base: bool) -> tuple[str, ...]:
    return (hsrb_model.BASE_JOINTS if use_base else ()) + hsrb_model.ARM_JOINTS


def solve_ik(
    kin: HsrKinematics,
    target_pose_map: np.ndarray,
    frame: str = "hand_palm_link",
    q0: Mapping[str, float] | None = None,
    *,
    use_base: bool = True,
    base_bounds: Sequence[tuple[float, float]] | None = None,
    max_iters: int = 200,
    tol_pos: float = 0.002,
    tol_rot: float = 0.02,
    weights: Mapping[str, float] | None = None,
    posture: Mapping[str, float] | None = None,
    posture_gain: float = 0.05,
    restarts: int = 4,
    seed: int = 0,
    rot_scale: float = 0.3,
) -> IKResult:
    """Joint positions that put ``frame`` at ``target_pose_map``.

    Args:
        kin: the model.
        target_pose_map: 4x4 pose of ``frame`` in the map frame.
        frame: the frame to place (the palm: +z is the approach direction).
        q0: the start (all joints; missing ones are zero). The head keeps its values.
        use_base: solve base x, y and yaw too (whole body); else the base stays at q0's.
        base_bounds: optional ((x_lo, x_hi), (y_lo, y_hi)[, (yaw_lo, yaw_hi)]) box for the
            base joints, e.g. the free area around a placement.
        max_iters: iterations per attempt (the first attempt and each restart).
        tol_pos: metres; tol_rot: radians.
        weights: per-joint cost of motion (larger: used less); DEFAULT_WEIGHTS otherwise.
        posture: null-space target for the arm (COMFORT_POSTURE by default).
        posture_gain: fraction of the posture error pulled per iteration, in the null space.
        restarts: further attempts from seeded random arm configurations if the first fails.
        seed: seeds the restarts' generator.
        rot_scale: metres per radian when position and rotation errors are weighed together
            in the step acceptance (the palm is ~0.3 m from the wrist).

    Returns:
        An :class:`IKResult`; ``success`` False means no attempt met both tolerances.
    """
    target = np.asarray(target_pose_map, dtype=float)
    if target.shape != (4, 4):
        raise ValueError(f"target_pose_map must be 4x4, got {target.shape}")
    names = _variables(use_base)
    cols = kin.indices(names)
    w = dict(DEFAULT_WEIGHTS)
    if weights:
        w.update(weights)
    w_inv = np.array([1.0 / max(w.get(n, 1.0), 1e-9) for n in names])
    lower, upper = kin.lower[cols].copy(), kin.upper[cols].copy()
    if use_base and base_bounds is not None:
        for k, (lo, hi) in enumerate(base_bounds):
            lower[k], upper[k] = max(lower[k], lo), min(upper[k], hi)
    posture_map = dict(COMFORT_POSTURE if posture is None else posture)
    posture_idx = np.array([k for k, n in enumerate(names) if n in posture_map], dtype=int)
    posture_val = np.array([posture_map[names[k]] for k in posture_idx])
    scale = np.array([1.0, 1.0, 1.0, rot_scale, rot_scale, rot_scale])

    q_start = kin.q_from_dict(q0 or {})
    q_start[cols] = np.clip(q_start[cols], lower, upper)
    kin.apply_mimic(q_start)

    rng = np.random.default_rng(seed)
    total_iters = 0
    best_q, best_cost, best_err = q_start.copy(), math.inf, np.full(6, math.inf)
    for attempt in range(restarts + 1):
        q = q_start.copy()
        if attempt > 0:
            q = _restart_seed(kin, q_start, target, frame, rng, scale)
        q, err, iters = _dls(
            kin,
            q,
            target,
            frame,
            cols,
            lower,
            upper,
            w_inv,
            scale,
            posture_idx,
            posture_val,
            posture_gain,
            max_iters,
            tol_pos,
            tol_rot,
        )
        total_iters += iters
        cost = float(np.linalg.norm(err[:3]) + rot_scale * np.linalg.norm(err[3:]))
        if cost < best_cost:
            best_q, best_cost, best_err = q, cost, err
        if np.linalg.norm(err[:3]) <= tol_pos and np.linalg.norm(err[3:]) <= tol_rot:
            break
    pos_err, rot_err = float(np.linalg.norm(best_err[:3])), float(np.linalg.norm(best_err[3:]))
    return IKResult(pos_err <= tol_pos and rot_err <= tol_rot, kin.dict_from_q(best_q), pos_err, rot_err, total_iters)


def _restart_seed(
    kin: HsrKinematics,
    q_start: np.ndarray,
    target: np.ndarray,
    frame: str,
    rng: np.random.Generator,
    scale: np.ndarray,
    candidates: int = 24,
) -> np.ndarray:
    """A restart: of ``candidates`` random arm configurations, the one nearest the target.

    The base stays where the start put it; the search then only has to finish the job.
    """
    arm = np.array([kin.index(n) for n in hsrb_model.ARM_JOINTS])
    draws = rng.uniform(kin.lower[arm], kin.upper[arm], size=(candidates, len(arm)))
    best, best_cost = q_start, math.inf
    fid = kin.frame_id(frame)
    for row in draws:
        q = q_start.copy()
        q[arm] = row
        kin.apply_mimic(q)
        pin.forwardKinematics(kin.model, kin.data, q)
        pose = pin.updateFramePlacement(kin.model, kin.data, fid).homogeneous
        cost = float(np.linalg.norm(scale * pose_error(pose, target)))
        if cost < best_cost:
            best, best_cost = q, cost
    return best


def _dls(
    kin: HsrKinematics,
    q: np.ndarray,
    target: np.ndarray,
    frame: str,
    cols: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    w_inv: np.ndarray,
    scale: np.ndarray,
    posture_idx: np.ndarray,
    posture_val: np.ndarray,
    posture_gain: float,
    max_iters: int,
    tol_pos: float,
    tol_rot: float,
) -> tuple[np.ndarray, np.ndarray, int]:
    """One damped-least-squares descent from ``q``; returns (q, error, iterations)."""
    lam = 1e-2
    max_step = 0.4  # trust radius on the joint step (rad or m)
    pose, jac = kin.frame_pose_and_jacobian(q, frame, cols)
    err = pose_error(pose, target)
    cost = float(np.linalg.norm(scale * err))
    n = len(cols)
    iters = 0
    for iters in range(1, max_iters + 1):
        if np.linalg.norm(err[:3]) <= tol_pos and np.linalg.norm(err[3:]) <= tol_rot:
            iters -= 1
            break
        js = scale[:, None] * jac
        # pull toward the posture (applied through the null-space projector below)
        pull = np.zeros(n)
        if len(posture_idx) and posture_gain > 0.0:
            pull[posture_idx] = posture_gain * (posture_val - q[cols[posture_idx]])
        # active set: a joint whose step would cross its limit is fixed at the limit and the
        # step re-solved with the others, so that clamping does not stall the descent
        active = np.ones(n, dtype=bool)
        fixed_dq = np.zeros(n)
        q_var = q[cols]
        for _ in range(n):
            wa = np.where(active, w_inv, 0.0)
            jw = js * wa[None, :]
            a = jw @ js.T + (lam**2) * np.eye(6)
            residual = scale * err - js @ fixed_dq
            dq = jw.T @ np.linalg.solve(a, residual)
            p_act = np.where(active, pull, 0.0)
            dq += p_act - jw.T @ np.linalg.solve(a, js @ p_act)
            dq = np.where(active, dq, 0.0) + fixed_dq
            over = active & ((q_var + dq > upper + 1e-12) | (q_var + dq < lower - 1e-12))
            if not over.any():
                break
            fixed_dq[over] = np.clip(q_var + dq, lower, upper)[over] - q_var[over]
            active &= ~over
        norm = float(np.max(np.abs(dq)))
        if norm > max_step:
            dq *= max_step / norm
        q_new = q.copy()
        q_new[cols] = np.clip(q_var + dq, lower, upper)
        kin.apply_mimic(q_new)
        pose_new, jac_new = kin.frame_pose_and_jacobian(q_new, frame, cols)
        err_new = pose_error(pose_new, target)
        cost_new = float(np.linalg.norm(scale * err_new))
        if cost_new < cost:
            q, pose, jac, err, cost = q_new, pose_new, jac_new, err_new, cost_new
            lam = max(lam * 0.5, 1e-4)
        else:
            lam *= 4.0
            if lam > 1.0:
                break  # no descent even with heavy damping: a local minimum; restart instead
    return q, err, iters
