"""Collision-checked joint-space motion for the arm (and optionally the base), with OMPL.

:func:`plan_joint_path` plans with RRTConnect in a ``RealVectorStateSpace`` over the chosen
joints, bounded by their limits, against a validity callback the caller supplies (the
simulator checks whole-body configurations against its scene; tests use synthetic ones). The
raw path is shortened by deterministic shortcutting. :func:`time_parameterize` times a path at
the joint velocity limits of ``hsrb_model.JOINTS`` (never faster), and
:func:`cartesian_approach` makes the straight palm moves of a grasp (approach along +z, lift,
retreat) by successive IK.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence

import numpy as np

from capermoma_bt.planning.ik import solve_ik
from capermoma_bt.planning.kinematics import HsrKinematics
from capermoma_bt.planning.work_budget import seed_ompl, work_budget
from capermoma_bt.robot import hsrb_model

Config = dict[str, float]
ValidityFn = Callable[[Mapping[str, float]], bool]

#: Bounds for the base joints when they are planned: this far around start and goal (m, rad).
BASE_PLANNING_MARGIN = (0.5, 0.5, math.pi / 2)


def _full(
    kin: HsrKinematics, base: Mapping[str, float], joints: Sequence[str], values: Sequence[float] | np.ndarray
) -> Config:
    """A whole-body dict: ``base`` with ``joints`` replaced, torso following the arm lift."""
    out = dict(base)
    for name, value in zip(joints, values, strict=False):
        out[name] = float(value)
    if "arm_lift_joint" in out:
        out["torso_lift_joint"] = hsrb_model.TORSO_RATIO * out["arm_lift_joint"]
    return out


def _bounds(
    kin: HsrKinematics,
    joints: Sequence[str],
    start: np.ndarray,
    goal: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    lo = np.array([kin.limits(j)[0] for j in joints])
    hi = np.array([kin.limits(j)[1] for j in joints])
    for k, name in enumerate(joints):
        if name in hsrb_model.BASE_JOINTS:
            margin = BASE_PLANNING_MARGIN[hsrb_model.BASE_JOINTS.index(name)]
            lo[k] = max(lo[k], min(start[k], goal[k]) - margin)
            hi[k] = min(hi[k], max(start[k], goal[k]) + margin)
    return lo, hi


def _segment_valid(a: np.ndarray, b: np.ndarray, resolution: float, check: Callable[[np.ndarray], bool]) -> bool:
    """Whether every state every ``resolution`` (max-norm over joints) between a and b is valid."""
    n = max(int(math.ceil(float(np.max(np.abs(b - a))) / resolution)), 1)
    # check the middle first: a collision is found sooner on average (bisection order)
    order = _bisection_order(n)
    for k in order:
        if not check(a + (k / n) * (b - a)):
            return False
    return True


def _bisection_order(n: int) -> list[int]:
    """Indices 1..n-1 coarse to fine (by the largest power of two dividing them), then n."""
    return sorted(range(1, n), key=lambda k: (-(k & -k), k)) + [n]


def shortcut_joint_path(
    path: np.ndarray,
    resolution: float,
    check: Callable[[np.ndarray], bool],
    rng: np.random.Generator,
    attempts: int = 60,
) -> np.ndarray:
    """Greedy vertex shortcutting, then random shortcuts between points on the path's legs."""
    pts = _greedy_shortcut(np.asarray(path, dtype=float), resolution, check)
    for _ in range(attempts):
        if len(pts) < 3:
            break
        i1, i2 = np.sort(rng.choice(len(pts) - 1, size=2, replace=False))
        t1, t2 = rng.uniform(0.0, 1.0, 2)
        p1 = pts[i1] + t1 * (pts[i1 + 1] - pts[i1])
        p2 = pts[i2] + t2 * (pts[i2 + 1] - pts[i2])
        if _segment_valid(p1, p2, resolution, check):
            pts = np.vstack([pts[: i1 + 1], p1, p2, pts[i2 + 1 :]])
    # the random cuts leave vertices close to old ones: a last greedy pass removes them
    return _greedy_shortcut(pts, resolution, check)


def _greedy_shortcut(pts: np.ndarray, resolution: float, check: Callable[[np.ndarray], bool]) -> np.ndarray:
    """From each kept vertex, jump to the farthest later vertex in straight reach."""
    out, i = [pts[0]], 0
    while i < len(pts) - 1:
        j = len(pts) - 1
        while j > i + 1 and not _segment_valid(pts[i], pts[j], resolution, check):
            j -= 1
        out.append(pts[j])
        i = j
    return np.array(out)


def plan_joint_path(
    kin: HsrKinematics,
    q_start: Mapping[str, float],
    q_goal: Mapping[str, float],
    joints: Sequence[str],
    is_valid: ValidityFn,
    *,
    time_limit: float = 1.0,
    seed: int = 0,
    resolution: float = 0.02,
    simplify: bool = True,
) -> list[Config] | None:
    """A collision-free joint path from ``q_start`` to ``q_goal``, or None.

    Args:
        kin: the model (joint limits).
        q_start, q_goal: whole-body configurations; joints not in ``joints`` keep ``q_start``'s
            values along the path (the goal's values of those are ignored).
        joints: the planned joints, e.g. ``hsrb_model.ARM_JOINTS`` (+ ``BASE_JOINTS``);
            base joints are bounded to ``BASE_PLANNING_MARGIN`` around start and goal.
        is_valid: whole-body configuration -> collision-free? (called many times; the torso
            entry is set from the arm lift).
        time_limit: RRTConnect's budget, seconds of compute.
        seed: fixes OMPL's sampling and the shortcutting.
        resolution: the largest joint change (rad or m) between two checked states.
        simplify: shortcut the raw path.

    Returns:
        Whole-body waypoints from start to goal (start and goal included, goal with the
        planned joints at ``q_goal``'s values), or None when start or goal is invalid or no
        path was found in time.
    """
    joints = list(joints)
    if not joints:
        raise ValueError("plan_joint_path needs at least one joint")
    for name in joints:
        kin.index(name)  # raises KeyError with the known names for a typo
    base = {n: float(v) for n, v in q_start.items()}
    start = np.array([float(q_start.get(j, 0.0)) for j in joints])
    goal = np.array([float(q_goal.get(j, 0.0)) for j in joints])
    lo, hi = _bounds(kin, joints, start, goal)
    if np.any(start < lo - 1e-9) or np.any(start > hi + 1e-9) or np.any(goal < lo - 1e-9) or np.any(goal > hi + 1e-9):
        return None

    def check(values: np.ndarray) -> bool:
        return bool(is_valid(_full(kin, base, joints, values)))

    if not check(start) or not check(goal):
        return None
    if _segment_valid(start, goal, resolution, check):
        raw = np.array([start, goal])
    else:
        planned = _ompl_joint_plan(joints, start, goal, lo, hi, check, time_limit, seed, resolution)
        if planned is None:
            return None
        raw = planned
        raw[0], raw[-1] = start, goal
    pts = raw
    if simplify and len(pts) > 2:
        pts = shortcut_joint_path(pts, resolution, check, np.random.default_rng(seed))
    return [_full(kin, base, joints, row) for row in pts]


#: Validity checks per second of ``time_limit`` (a collision check of the arm takes ~70 us here).
ARM_CHECKS_PER_SECOND = 20_000


def _ompl_joint_plan(
    joints: Sequence[str],
    start: np.ndarray,
    goal: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    check: Callable[[np.ndarray], bool],
    time_limit: float,
    seed: int,
    resolution: float,
) -> np.ndarray | None:
    from ompl import base as ob  # noqa: PLC0415 - OMPL is imported on first plan; tree tooling never loads it
    from ompl import geometric as og  # noqa: PLC0415 - OMPL is imported on first plan; tree tooling never loads it
    from ompl import util as ou  # noqa: PLC0415 - OMPL is imported on first plan; tree tooling never loads it

    ou.setLogLevel(ou.LOG_WARN)
    seed_ompl(seed)
    dim = len(joints)
    space = ob.RealVectorStateSpace(dim)
    bounds = ob.RealVectorBounds(dim)
    for k in range(dim):
        bounds.setLow(k, float(lo[k]))
        bounds.setHigh(k, float(hi[k]))
    space.setBounds(bounds)
    setup = og.SimpleSetup(space)
    buf = np.empty(dim)

    budget = work_budget(time_limit, ARM_CHECKS_PER_SECOND, "arm motion planning")
    counter = budget.counter

    def valid(state) -> bool:
        counter[0] += 1
        for k in range(dim):
            buf[k] = state[k]
        return check(buf)

    setup.setStateValidityChecker(valid)
    info = setup.getSpaceInformation()
    # OMPL's resolution is a fraction of the space's extent (Euclidean); resolution here is a
    # per-joint step, and a Euclidean step of ``resolution`` never moves one joint by more
    info.setStateValidityCheckingResolution(resolution / space.getMaximumExtent())
    s, g = space.allocState(), space.allocState()
    for k in range(dim):
        s[k], g[k] = float(start[k]), float(goal[k])
    setup.setStartAndGoalStates(s, g)
    setup.setPlanner(og.RRTConnect(info))
    setup.solve(budget.ptc)
    budget.check()
    if not setup.haveExactSolutionPath():
        return None
    states = setup.getSolutionPath().getStates()
    return np.array([[st[k] for k in range(dim)] for st in states], dtype=float)


def time_parameterize(
    path: Sequence[Mapping[str, float]],
    velocity_limits: Mapping[str, float] | None = None,
    acceleration_limits: Mapping[str, float] | None = None,
) -> list[tuple[float, Config]]:
    """Times for the waypoints of a joint path: each leg as fast as its slowest joint allows.

    A leg takes ``max_j T_j`` where ``T_j = |dq_j| / v_j`` (velocity limits only), or the
    trapezoid time ``|dq_j| / v_j + v_j / a_j`` (``2 sqrt(|dq_j| / a_j)`` for short moves)
    when acceleration limits are given; the joints move together, stopping at each waypoint.
    The torso is included when present (its limit 0.1 m/s and the 0.5 ratio to the arm lift's
    0.2 m/s give the same time).

    Args:
        path: whole-body waypoints.
        velocity_limits: joint -> limit; hsrb_model.JOINTS' values by default.
        acceleration_limits: joint -> limit; None: instant speed changes.

    Returns:
        [(t, q)] with t starting at 0, non-decreasing.
    """
    limits = {j.name: j.velocity for j in hsrb_model.JOINTS if j.type != "fixed"}
    if velocity_limits:
        limits.update(velocity_limits)
    if not path:
        return []
    out = [(0.0, dict(path[0]))]
    t = 0.0
    for prev, cur in zip(path[:-1], path[1:], strict=True):
        leg = 0.0
        for name, value in cur.items():
            if name not in prev:
                continue
            dq = abs(float(value) - float(prev[name]))
            if dq <= 0.0:
                continue
            v = limits.get(name)
            if v is None or v <= 0.0:
                raise ValueError(f"no velocity limit for joint {name!r}")
            a = None if acceleration_limits is None else acceleration_limits.get(name)
            if a is None or a <= 0.0:
                leg_j = dq / v
            elif dq > v * v / a:
                leg_j = dq / v + v / a
            else:
                leg_j = 2.0 * math.sqrt(dq / a)
            leg = max(leg, leg_j)
        t += leg
        out.append((t, dict(cur)))
    return out


def sample_trajectory(timed: Sequence[tuple[float, Mapping[str, float]]], t: float) -> Config:
    """The configuration at time ``t`` of a timed path (linear between waypoints, clamped)."""
    if not timed:
        raise ValueError("empty trajectory")
    if t <= timed[0][0]:
        return dict(timed[0][1])
    for (t0, q0), (t1, q1) in zip(timed[:-1], timed[1:], strict=True):
        if t <= t1:
            u = 0.0 if t1 <= t0 else (t - t0) / (t1 - t0)
            return {n: float(q0[n]) + u * (float(q1.get(n, q0[n])) - float(q0[n])) for n in q0}
    return dict(timed[-1][1])


def cartesian_approach(
    kin: HsrKinematics,
    q_start: Mapping[str, float],
    direction_palm_z: float | Sequence[float] = 1.0,
    distance: float = 0.1,
    steps: int = 10,
    *,
    frame: str = "hand_palm_link",
    direction_frame: str = "palm",
    use_base: bool = True,
    tol_pos: float = 0.002,
    tol_rot: float = 0.02,
    weights: Mapping[str, float] | None = None,
) -> list[Config] | None:
    """Waypoints moving ``frame`` in a straight line, orientation held, by successive IK.

    Args:
        kin: the model.
        q_start: whole-body start.
        direction_palm_z: the direction of motion: a number ``s`` means ``s`` times the palm's
            own +z (1: approach, -1: retreat), or a 3-vector, in the palm frame
            (``direction_frame="palm"``) or the map frame (``"map"``, e.g. (0, 0, 1) to lift).
        distance: metres along the direction.
        steps: number of equal steps (waypoints after the start).
        frame: the moved frame.
        direction_frame: "palm" or "map".
        use_base: let the base help (whole body); the arm alone can only make some lines.
        tol_pos, tol_rot: IK tolerances per waypoint.
        weights: IK joint weights (ik.DEFAULT_WEIGHTS: the base moves before the arm does).

    Returns:
        ``steps + 1`` whole-body waypoints (the start first), or None if a waypoint has no IK
        solution within tolerance.
    """
    if steps < 1:
        raise ValueError("steps must be >= 1")
    start_pose = kin.fk(q_start, frame)
    if np.isscalar(direction_palm_z):
        d_local = np.array([0.0, 0.0, float(direction_palm_z)])  # type: ignore[arg-type]
        direction_frame = "palm"
    else:
        d_local = np.asarray(direction_palm_z, dtype=float).reshape(3)
    n = float(np.linalg.norm(d_local))
    if n <= 0.0:
        raise ValueError("direction must not be zero")
    if direction_frame == "palm":
        d_map = start_pose[:3, :3] @ (d_local / n)
    elif direction_frame == "map":
        d_map = d_local / n
    else:
        raise ValueError(f"direction_frame must be 'palm' or 'map', not {direction_frame!r}")
    out: list[Config] = [kin.dict_from_q(kin.as_q(q_start))]
    current = out[0]
    for k in range(1, steps + 1):
        target = start_pose.copy()
        target[:3, 3] = start_pose[:3, 3] + d_map * (distance * k / steps)
        result = solve_ik(
            kin,
            target,
            frame,
            current,
            use_base=use_base,
            tol_pos=tol_pos,
            tol_rot=tol_rot,
            restarts=0,
            posture_gain=0.0,
            weights=weights,
        )
        if not result.success:
            return None
        current = result.q
        out.append(current)
    return out
