"""2-D base planning on an occupancy grid (OMPL), path smoothing, and a path follower.

Grid convention (shared with the mapping package): ``blocked`` is an ``(H, W)`` bool array,
``blocked[iy, ix]`` is the cell covering ``x in [x0 + ix * res, x0 + (ix + 1) * res)`` and
``y in [y0 + iy * res, ...)``, where ``origin_xy = (x0, y0)`` is the outer corner of cell
(0, 0). Pass the grid already inflated by the robot radius plus inflation (0.30 + 0.10 m for
the HSR): the planner treats the robot as a point. Everything outside the grid is blocked.

Planning: RRTConnect in a ``RealVectorStateSpace(2)`` (the HSR is omnidirectional, so the
heading is not part of the path; the follower turns while it drives), motions checked every
half cell, seeded through ``ompl.util.RNG.setSeed`` so a seed fixes the result (RRTConnect
stops at its first solution, so the time limit only decides success, not which path). The raw
path is shortcut greedily and smoothed by Chaikin corner cutting (its limit is the quadratic
B-spline of the polyline), every new segment checked against the grid.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum
from typing import Sequence

import numpy as np

from capermoma_bt.geometry import wrap_angle
from capermoma_bt.lazy_modules import lazy_module
from capermoma_bt.robot import hsrb_model
from capermoma_bt.robot.interface import Pose2D

ndimage = lazy_module("scipy.ndimage")
sparse = lazy_module("scipy.sparse")
csgraph = lazy_module("scipy.sparse.csgraph")


class PlanFailure(str, Enum):
    """Why :func:`plan_path` found no path."""

    START_BLOCKED = "start_blocked"   # start in an obstacle and no free cell within the escape radius
    GOAL_BLOCKED = "goal_blocked"     # goal in a blocked (inflated) cell or off the grid
    NO_PATH = "no_path"               # start and goal not connected, or OMPL ran out of time


@dataclass(frozen=True)
class Path2D:
    """A polyline for the base, map frame.

    Attributes:
        points: (N, 2) waypoints, N >= 2; the first is the requested start.
        escape_length: length of the leading part that runs through blocked cells (the way out
            when the start lay inside the inflated area); 0 otherwise.
    """

    points: np.ndarray
    escape_length: float = 0.0

    def __post_init__(self) -> None:
        pts = np.asarray(self.points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 2:
            raise ValueError("Path2D needs at least two (x, y) points")
        object.__setattr__(self, "points", pts)

    @property
    def cumulative(self) -> np.ndarray:
        """Arc length at each waypoint, (N,)."""
        seg = np.linalg.norm(np.diff(self.points, axis=0), axis=1)
        return np.concatenate([[0.0], np.cumsum(seg)])

    def length(self) -> float:
        return float(self.cumulative[-1])

    @property
    def start(self) -> np.ndarray:
        return self.points[0]

    @property
    def goal(self) -> np.ndarray:
        return self.points[-1]

    def point_at(self, s: float) -> np.ndarray:
        """The point at arc length ``s`` (clamped to the path)."""
        cum = self.cumulative
        s = float(np.clip(s, 0.0, cum[-1]))
        i = int(np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(cum) - 2))
        span = cum[i + 1] - cum[i]
        t = 0.0 if span <= 0.0 else (s - cum[i]) / span
        return self.points[i] + t * (self.points[i + 1] - self.points[i])

    def tangent_at(self, s: float) -> np.ndarray:
        """Unit direction of travel at arc length ``s``."""
        cum = self.cumulative
        s = float(np.clip(s, 0.0, cum[-1]))
        i = int(np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(cum) - 2))
        # skip zero-length segments
        for j in list(range(i, len(cum) - 1)) + list(range(i - 1, -1, -1)):
            d = self.points[j + 1] - self.points[j]
            n = float(np.linalg.norm(d))
            if n > 1e-12:
                return d / n
        return np.array([1.0, 0.0])

    def project(self, xy: np.ndarray, s_min: float = 0.0, s_max: float = math.inf) -> float:
        """Arc length of the point of the path nearest to ``xy``, searched within [s_min, s_max]."""
        pts, cum = self.points, self.cumulative
        s_min, s_max = max(s_min, 0.0), min(s_max, float(cum[-1]))
        if s_max <= s_min:
            return s_min
        a, d = pts[:-1], np.diff(pts, axis=0)
        seg_len = np.diff(cum)
        # each segment's parameter range inside the window; segments outside it drop out
        t_lo = np.clip((s_min - cum[:-1]) / np.maximum(seg_len, 1e-12), 0.0, 1.0)
        t_hi = np.clip((s_max - cum[:-1]) / np.maximum(seg_len, 1e-12), 0.0, 1.0)
        usable = (cum[:-1] <= s_max) & (cum[1:] >= s_min)
        t = np.einsum("ij,ij->i", np.asarray(xy, dtype=float) - a, d) / np.maximum(seg_len**2, 1e-18)
        t = np.clip(t, t_lo, t_hi)
        dist = np.linalg.norm(a + t[:, None] * d - np.asarray(xy, dtype=float), axis=1)
        dist[~usable] = np.inf
        k = int(np.argmin(dist))
        if not np.isfinite(dist[k]):
            return s_min
        return float(cum[k] + t[k] * seg_len[k])

    def sample(self, step: float) -> np.ndarray:
        """Points every ``step`` metres along the path, both ends included, (M, 2)."""
        total = self.length()
        n = max(int(math.ceil(total / max(step, 1e-6))), 1)
        return np.array([self.point_at(v) for v in np.linspace(0.0, total, n + 1)])


@dataclass(frozen=True)
class PathPlanResult:
    """What :func:`plan_path_result` returns: a path, or the reason there is none."""

    path: Path2D | None
    failure: PlanFailure | None
    start_used_xy: tuple[float, float] | None = None  # the free cell planning began from
    raw_waypoints: int = 0                            # waypoints of OMPL's path before smoothing

    @property
    def ok(self) -> bool:
        return self.path is not None


# ------------------------------------------------------------------------------- grid helpers
class _Grid:
    """The blocked array with its geometry; point and segment checks, vectorised."""

    def __init__(self, blocked: np.ndarray, resolution: float, origin_xy: Sequence[float]) -> None:
        blocked = np.asarray(blocked, dtype=bool)
        if blocked.ndim != 2 or blocked.size == 0:
            raise ValueError(f"blocked must be a non-empty (H, W) array, got shape {blocked.shape}")
        if not resolution > 0.0:
            raise ValueError(f"resolution must be positive, got {resolution}")
        self.blocked = blocked
        self.res = float(resolution)
        self.x0, self.y0 = float(origin_xy[0]), float(origin_xy[1])
        self.h, self.w = blocked.shape

    def cell(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        ix = np.floor((xy[:, 0] - self.x0) / self.res).astype(np.int64)
        iy = np.floor((xy[:, 1] - self.y0) / self.res).astype(np.int64)
        return iy, ix

    def center(self, iy: int, ix: int) -> np.ndarray:
        return np.array([self.x0 + (ix + 0.5) * self.res, self.y0 + (iy + 0.5) * self.res])

    def blocked_at(self, xy: np.ndarray) -> np.ndarray:
        """Bool per point; off-grid counts as blocked."""
        iy, ix = self.cell(xy)
        inside = (iy >= 0) & (iy < self.h) & (ix >= 0) & (ix < self.w)
        out = np.ones(len(iy), dtype=bool)
        out[inside] = self.blocked[iy[inside], ix[inside]]
        return out

    def free_point(self, x: float, y: float) -> bool:
        ix = math.floor((x - self.x0) / self.res)
        iy = math.floor((y - self.y0) / self.res)
        if ix < 0 or iy < 0 or ix >= self.w or iy >= self.h:
            return False
        return not self.blocked[iy, ix]

    def segment_free(self, a: np.ndarray, b: np.ndarray) -> bool:
        """Whether the segment a-b stays in free cells (checked every half cell)."""
        n = max(int(math.ceil(float(np.linalg.norm(b - a)) / (0.5 * self.res))), 1)
        t = np.linspace(0.0, 1.0, n + 1)[:, None]
        return not bool(np.any(self.blocked_at(a + t * (b - a))))

    def nearest_free(self, xy: np.ndarray, max_dist: float) -> np.ndarray | None:
        """Centre of the free cell nearest to ``xy`` within ``max_dist`` metres, or None."""
        iy, ix = (int(v[0]) for v in self.cell(xy))
        r = int(math.ceil(max_dist / self.res)) + 1
        y_lo, y_hi = max(iy - r, 0), min(iy + r + 1, self.h)
        x_lo, x_hi = max(ix - r, 0), min(ix + r + 1, self.w)
        if y_lo >= y_hi or x_lo >= x_hi:
            return None
        window = ~self.blocked[y_lo:y_hi, x_lo:x_hi]
        if not window.any():
            return None
        fy, fx = np.nonzero(window)
        centers = np.stack([self.x0 + (fx + x_lo + 0.5) * self.res, self.y0 + (fy + y_lo + 0.5) * self.res], 1)
        d = np.linalg.norm(centers - np.asarray(xy, dtype=float).reshape(2), axis=1)
        k = int(np.argmin(d))  # argmin takes the first minimum: row-major order, deterministic
        return centers[k] if d[k] <= max_dist else None


# ------------------------------------------------------------------------------- smoothing
def shortcut(points: np.ndarray, grid: _Grid) -> np.ndarray:
    """Greedy shortcutting: from each kept waypoint jump to the farthest one in straight sight."""
    pts = np.asarray(points, dtype=float)
    out = [pts[0]]
    i = 0
    while i < len(pts) - 1:
        j = len(pts) - 1
        while j > i + 1 and not grid.segment_free(pts[i], pts[j]):
            j -= 1
        out.append(pts[j])
        i = j
    return np.array(out)


def random_shortcuts(points: np.ndarray, grid: _Grid, rng: np.random.Generator, attempts: int = 80,
                     ) -> np.ndarray:
    """Shortcuts between random points anywhere on the path (not only its vertices).

    Two arc-length positions are drawn; if the straight segment between them is free, it
    replaces the stretch between them. This is what lets a path with far-off RRT vertices
    tighten around a corner; the greedy vertex pass alone cannot.
    """
    pts = np.asarray(points, dtype=float)
    for _ in range(attempts):
        cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
        total = float(cum[-1])
        s1, s2 = np.sort(rng.uniform(0.0, total, 2))
        if s2 - s1 < 2.0 * grid.res:
            continue
        i1 = int(np.clip(np.searchsorted(cum, s1, side="right") - 1, 0, len(pts) - 2))
        i2 = int(np.clip(np.searchsorted(cum, s2, side="right") - 1, 0, len(pts) - 2))
        if i1 == i2:
            continue  # on one segment already straight
        p1 = pts[i1] + (s1 - cum[i1]) / max(cum[i1 + 1] - cum[i1], 1e-12) * (pts[i1 + 1] - pts[i1])
        p2 = pts[i2] + (s2 - cum[i2]) / max(cum[i2 + 1] - cum[i2], 1e-12) * (pts[i2 + 1] - pts[i2])
        if grid.segment_free(p1, p2):
            pts = np.vstack([pts[: i1 + 1], p1, p2, pts[i2 + 1:]])
    return pts


def chaikin_smooth(points: np.ndarray, grid: _Grid, iterations: int = 3) -> np.ndarray:
    """Corner cutting (1/4, 3/4) that keeps a corner wherever its cut would hit the grid.

    Cutting the corner at ``p_i`` replaces it by ``R = p_i + (p_{i-1} - p_i)/4`` and
    ``Q = p_i + (p_{i+1} - p_i)/4``; only the new segment R-Q needs a check, the rest lies on
    the old segments. The ends stay where they are.
    """
    pts = np.asarray(points, dtype=float)
    for _ in range(iterations):
        if len(pts) < 3:
            break
        out = [pts[0]]
        for i in range(1, len(pts) - 1):
            r = pts[i] + 0.25 * (pts[i - 1] - pts[i])
            q = pts[i] + 0.25 * (pts[i + 1] - pts[i])
            if grid.segment_free(r, q):
                out.extend([r, q])
            else:
                out.append(pts[i])
        out.append(pts[-1])
        pts = np.array(out)
    # drop (near-)duplicate points the cutting can leave on short segments
    keep = [0] + [k for k in range(1, len(pts)) if np.linalg.norm(pts[k] - pts[k - 1]) > 1e-6]
    return pts[keep]


# ------------------------------------------------------------------------------- planning
def _ompl_seed(seed: int) -> int:
    # OMPL ignores a seed of 0; any fixed, positive mapping keeps runs reproducible
    return int(seed) % 2_147_483_646 + 1


def seed_ompl(seed: int) -> None:
    """Seed OMPL's generator of per-instance seeds (silencing its "already started" notice).

    OMPL re-seeds its seed sequence even after sampling has begun, so instances created after
    this call (planner, samplers, simplifier) draw the same numbers for the same seed.
    """
    from ompl import util as ou

    level = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_NONE)
    try:
        ou.RNG.setSeed(_ompl_seed(seed))
    finally:
        ou.setLogLevel(level)


#: Validity checks per second of ``time_limit``: the planners stop on work done, not on the clock.
NAV_CHECKS_PER_SECOND = 600_000
#: A plan is cut off after this many times its ``time_limit`` of wall time whatever the work done,
#: and never before :data:`WALL_CAP_MIN_S` (a guard against a hang, never reached in normal runs).
#: Reaching it ends the run (:class:`~capermoma_bt.errors.WallClockGuard`): it never hands a skill
#: another plan.
WALL_CAP_FACTOR = 10.0
#: The guard's floor in wall seconds: a machine out of memory and cores stalls a process for
#: seconds (measured: 2.5 s between two validity checks at a load of 15 on two cores), which is
#: no hang.
WALL_CAP_MIN_S = 60.0


class WorkBudget:
    """A counter of validity checks and an OMPL termination condition on it.

    Planning stops after ``time_limit * checks_per_second`` checks, the work a plan of
    ``time_limit`` seconds does on an unloaded machine, so that a seed gives the same plan (or the
    same failure) however busy the machine is. ``max(WALL_CAP_FACTOR * time_limit, WALL_CAP_MIN_S)``
    of wall time is only a hang guard: when it stops the planner, :meth:`check` raises
    :class:`~capermoma_bt.errors.WallClockGuard` instead of letting the cut-off plan (a function of
    the machine's load, not of the seed) reach the robot.

    Attributes:
        counter: ``[checks done]``; increment ``counter[0]`` in the validity checker.
        ptc: the termination condition to hand to ``solve``.
    """

    def __init__(self, time_limit: float, checks_per_second: float, what: str = "planning") -> None:
        import time

        from ompl import base as ob

        self.counter = [0]
        self.what = what
        self.time_limit = float(time_limit)
        self.max_checks = max(1, int(time_limit * checks_per_second))
        counter, max_checks, clock = self.counter, self.max_checks, time.perf_counter
        self.wall_cap_s = max(WALL_CAP_FACTOR * time_limit, WALL_CAP_MIN_S)
        deadline = clock() + self.wall_cap_s
        tripped = self._tripped = [False]

        def done() -> bool:  # a closure, not a bound method: no cycle through OMPL's object
            if counter[0] >= max_checks:
                return True
            if clock() > deadline:
                # Raising inside OMPL's callback would cross C++; flag it and raise after solve().
                tripped[0] = True
                return True
            return False

        self.ptc = ob.PlannerTerminationCondition(done)

    @property
    def tripped(self) -> bool:
        """Whether the wall-clock guard stopped the planner."""
        return self._tripped[0]

    def check(self) -> None:
        """Raise :class:`~capermoma_bt.errors.WallClockGuard` if the wall-clock guard stopped the planner."""
        if self.tripped:
            from capermoma_bt.errors import WallClockGuard

            raise WallClockGuard(f"{self.what} ran past {self.wall_cap_s:g} s of wall time (its budget: "
                                 f"{self.time_limit:g} s) after {self.counter[0]} of {self.max_checks} validity "
                                 "checks (the machine is starved or the planner hangs)")


def work_budget(time_limit: float, checks_per_second: float, what: str = "planning") -> WorkBudget:
    """The :class:`WorkBudget` of a plan of ``time_limit`` seconds at ``checks_per_second``."""
    return WorkBudget(time_limit, checks_per_second, what)


def _ompl_plan(grid: _Grid, start: np.ndarray, goal: np.ndarray, time_limit: float, seed: int,
               ) -> np.ndarray | None:
    from ompl import base as ob, geometric as og, util as ou

    ou.setLogLevel(ou.LOG_WARN)
    seed_ompl(seed)
    space = ob.RealVectorStateSpace(2)
    bounds = ob.RealVectorBounds(2)
    bounds.setLow(0, grid.x0)
    bounds.setHigh(0, grid.x0 + grid.w * grid.res)
    bounds.setLow(1, grid.y0)
    bounds.setHigh(1, grid.y0 + grid.h * grid.res)
    space.setBounds(bounds)
    setup = og.SimpleSetup(space)
    free_point = grid.free_point
    budget = work_budget(time_limit, NAV_CHECKS_PER_SECOND, "base path planning")
    counter = budget.counter

    def valid(state) -> bool:
        counter[0] += 1
        return free_point(state[0], state[1])

    setup.setStateValidityChecker(valid)
    info = setup.getSpaceInformation()
    # motion checks every half cell: the resolution is a fraction of the space's extent
    info.setStateValidityCheckingResolution(0.5 * grid.res / space.getMaximumExtent())
    s, g = space.allocState(), space.allocState()
    s[0], s[1] = float(start[0]), float(start[1])
    g[0], g[1] = float(goal[0]), float(goal[1])
    setup.setStartAndGoalStates(s, g)
    planner = og.RRTConnect(info)
    setup.setPlanner(planner)
    setup.solve(budget.ptc)
    budget.check()
    if not setup.haveExactSolutionPath():
        return None
    path = setup.getSolutionPath()
    return np.array([[st[0], st[1]] for st in path.getStates()], dtype=float)


def plan_path_result(blocked: np.ndarray, resolution: float, origin_xy: Sequence[float],
                     start_xy: Sequence[float], goal_xy: Sequence[float], *, time_limit: float = 0.2,
                     seed: int = 0, simplify: bool = True, escape_radius: float = 0.6,
                     ) -> PathPlanResult:
    """Plan a base path; like :func:`plan_path` but says why it failed.

    Args:
        blocked: (H, W) bool, True where the (inflated) grid forbids the robot's centre.
        resolution: cell size, metres.
        origin_xy: map coordinates of the outer corner of cell (0, 0).
        start_xy, goal_xy: map coordinates.
        time_limit: OMPL's budget, seconds of compute.
        seed: fixes OMPL's sampling; same inputs and seed, same path.
        simplify: shortcut and smooth the raw path.
        escape_radius: a start inside a blocked cell (the robot close to a table, inside the
            inflation) is allowed: planning begins at the nearest free cell within this
            radius, and the path's first leg is the straight way out to it
            (``Path2D.escape_length`` says how long).
    """
    grid = _Grid(blocked, resolution, origin_xy)
    start = np.asarray(start_xy, dtype=float).reshape(2)
    goal = np.asarray(goal_xy, dtype=float).reshape(2)

    def fail(reason: PlanFailure, used: np.ndarray | None = None) -> PathPlanResult:
        used_t = None if used is None else (float(used[0]), float(used[1]))
        return PathPlanResult(None, reason, used_t)

    if not grid.free_point(*goal):
        return fail(PlanFailure.GOAL_BLOCKED)
    plan_start = start
    escaping = not grid.free_point(*start)
    if escaping:
        free = grid.nearest_free(start, escape_radius)
        if free is None:
            return fail(PlanFailure.START_BLOCKED)
        plan_start = free
    # a connectivity test first: a disconnected goal fails at once, not after the time limit
    free_cells = ~grid.blocked
    labels, _ = ndimage.label(free_cells, structure=np.ones((3, 3), dtype=int))
    (sy,), (sx,) = grid.cell(plan_start)
    (gy,), (gx,) = grid.cell(goal)
    if labels[sy, sx] != labels[gy, gx]:
        return fail(PlanFailure.NO_PATH, plan_start)

    if grid.segment_free(plan_start, goal):
        raw = np.array([plan_start, goal])
    else:
        raw = _ompl_plan(grid, plan_start, goal, time_limit, seed)
        if raw is None:
            return fail(PlanFailure.NO_PATH, plan_start)
    pts = raw
    if simplify and len(pts) > 2:
        rng = np.random.default_rng(seed)
        pts = chaikin_smooth(shortcut(random_shortcuts(shortcut(pts, grid), grid, rng), grid), grid)
    escape = 0.0
    if escaping:
        escape = float(np.linalg.norm(plan_start - start))
        pts = np.vstack([start, pts])
    path = Path2D(pts, escape_length=escape)
    return PathPlanResult(path, None, (float(plan_start[0]), float(plan_start[1])), len(raw))


def plan_path(blocked: np.ndarray, resolution: float, origin_xy: Sequence[float],
              start_xy: Sequence[float], goal_xy: Sequence[float], *, time_limit: float = 0.2,
              seed: int = 0, simplify: bool = True) -> Path2D | None:
    """A collision-free, smoothed base path from start to goal on the grid, or None.

    See :func:`plan_path_result` for the arguments and the reason of a failure.
    """
    return plan_path_result(blocked, resolution, origin_xy, start_xy, goal_xy, time_limit=time_limit,
                            seed=seed, simplify=simplify).path


def grid_distance(blocked: np.ndarray, resolution: float, origin_xy: Sequence[float],
                  start_xy: Sequence[float]) -> np.ndarray:
    """Travel distance (metres) from ``start_xy`` to every cell, 8-connected Dijkstra.

    Blocked and unreachable cells get ``inf``. Diagonal steps cost sqrt(2) cells, so the value
    overestimates the any-angle distance by at most about 8 %. A start in a blocked cell gives
    all ``inf`` (move it to a free cell first, e.g. the start the planner used).
    """
    grid = _Grid(blocked, resolution, origin_xy)
    h, w = grid.h, grid.w
    out = np.full((h, w), np.inf)
    (sy,), (sx,) = grid.cell(np.asarray(start_xy, dtype=float))
    if not (0 <= sy < h and 0 <= sx < w) or grid.blocked[sy, sx]:
        return out
    free = ~grid.blocked
    idx = np.arange(h * w).reshape(h, w)
    rows, cols, costs = [], [], []
    for dy, dx in ((0, 1), (1, 0), (1, 1), (1, -1)):
        # pairs of free cells (a, b) with b = a + (dy, dx)
        xa = slice(max(0, -dx), w - max(0, dx))
        xb = slice(max(0, -dx) + dx, w - max(0, dx) + dx)
        ya, yb = slice(0, h - dy), slice(dy, h)
        both = free[ya, xa] & free[yb, xb]
        a, b = idx[ya, xa][both], idx[yb, xb][both]
        cost = resolution * (math.sqrt(2.0) if dx and dy else 1.0)
        rows.append(a)
        cols.append(b)
        costs.append(np.full(len(a), cost))
    graph = sparse.csr_matrix((np.concatenate(costs), (np.concatenate(rows), np.concatenate(cols))),
                              shape=(h * w, h * w))
    dist = csgraph.dijkstra(graph, directed=False, indices=int(idx[sy, sx]))
    out[:] = dist.reshape(h, w)
    out[grid.blocked] = np.inf
    return out


# ------------------------------------------------------------------------------- following
@dataclass(frozen=True)
class FollowerConfig:
    """Parameters of :class:`PathFollower`; limits default to the HSR's (hsrb_model)."""

    lookahead: float = 0.12            # pure-pursuit carrot distance, m (short: omnidirectional base tracks tightly)
    max_vel_xy: float = hsrb_model.BASE_MAX_VEL_XY       # norm of (vx, vy), m/s
    max_vel_theta: float = hsrb_model.BASE_MAX_VEL_THETA  # rad/s
    max_acc_xy: float = hsrb_model.BASE_MAX_ACC_XY        # m/s^2
    max_acc_theta: float = hsrb_model.BASE_MAX_ACC_THETA  # rad/s^2
    decel_xy: float = 0.6              # planned braking toward the goal, m/s^2 (gentler than the limit)
    decel_theta: float = 3.0           # planned braking of the turn, rad/s^2
    k_position: float = 1.5            # 1/s, final approach gain
    k_heading: float = 2.5             # 1/s, heading gain
    pos_tol: float = 0.03              # m
    heading_tol: float = 0.05          # rad
    final_heading_radius: float = 0.5  # m before the goal where the final heading takes over


class PathFollower:
    """Pure pursuit for an omnidirectional base, with a heading of its own.

    Translation follows a carrot ``lookahead`` metres ahead of the robot's projection on the
    path and slows down to stop at the goal; rotation independently turns the base toward
    ``face_point`` (keep a target in view while driving), else along the direction of travel
    and, in the last ``final_heading_radius`` metres, toward ``final_heading``. Commands are in
    the base frame, within the speed and acceleration limits of :class:`FollowerConfig`.

    Args:
        path: the path to follow.
        final_heading: heading (rad, map) to end with; None: keep the last travel direction
            (or face ``face_point``).
        face_point: a map (x, y) to keep the base's +x pointed at, the whole way.
        config: gains, tolerances and limits.
    """

    def __init__(self, path: Path2D, *, final_heading: float | None = None,
                 face_point: Sequence[float] | None = None, config: FollowerConfig = FollowerConfig()) -> None:
        self.path = path
        self.final_heading = final_heading
        self.face_point = None if face_point is None else np.asarray(face_point, dtype=float).reshape(2)
        self.config = config
        self.progress = 0.0
        self._last_cmd = np.zeros(3)
        self._length = path.length()

    # -------------------------------------------------------------------- heading goal
    def desired_heading(self, pose: Pose2D) -> float:
        xy = np.array([pose.x, pose.y])
        if self.face_point is not None:
            d = self.face_point - xy
            if float(np.linalg.norm(d)) > 1e-3:
                return math.atan2(d[1], d[0])
            return pose.theta
        remaining = float(np.linalg.norm(self.path.goal - xy))
        if self.final_heading is not None and (remaining < self.config.final_heading_radius
                                               or self._length < self.config.final_heading_radius):
            return float(self.final_heading)
        tangent = self.path.tangent_at(self.progress)
        return math.atan2(tangent[1], tangent[0])

    def _goal_heading(self, pose: Pose2D) -> float | None:
        """The heading that ``done`` checks (None: any)."""
        if self.face_point is not None:
            d = self.face_point - self.path.goal
            return math.atan2(d[1], d[0]) if float(np.linalg.norm(d)) > 1e-3 else None
        return None if self.final_heading is None else float(self.final_heading)

    # -------------------------------------------------------------------- stepping
    def step(self, pose: Pose2D, velocity: Sequence[float] | None, dt: float) -> tuple[float, float, float]:
        """The base-frame command (vx, vy, wz) for the next ``dt`` seconds.

        Args:
            pose: present base pose (map).
            velocity: present base-frame velocity (vx, vy, wz) if measured; None: the last
                command is assumed to have been reached (the acceleration ramp starts there).
            dt: control period, seconds (> 0).
        """
        cfg = self.config
        xy = np.array([pose.x, pose.y])
        window_back, window_ahead = 0.25, cfg.lookahead + 0.5
        self.progress = max(self.progress, self.path.project(xy, self.progress - window_back,
                                                             self.progress + window_ahead))
        goal = self.path.goal
        to_goal = goal - xy
        dist_goal = float(np.linalg.norm(to_goal))
        remaining = max(self._length - self.progress, 0.0)
        if remaining + 1e-9 < cfg.lookahead or dist_goal < cfg.lookahead * 0.5:
            carrot = goal
        else:
            carrot = self.path.point_at(self.progress + cfg.lookahead)
        to_carrot = carrot - xy
        n = float(np.linalg.norm(to_carrot))
        # brake so as to stop at the goal: v = sqrt(2 a d) far out, proportional close in
        brake_dist = max(remaining, dist_goal)
        speed = min(cfg.max_vel_xy, math.sqrt(2.0 * cfg.decel_xy * brake_dist))
        if carrot is goal:
            speed = min(speed, cfg.k_position * dist_goal)
        if dist_goal < cfg.pos_tol * 0.5:
            speed = 0.0
        v_map = (to_carrot / n) * speed if n > 1e-9 else np.zeros(2)
        # heading
        err = wrap_angle(self.desired_heading(pose) - pose.theta)
        wz = math.copysign(min(cfg.max_vel_theta, cfg.k_heading * abs(err),
                               math.sqrt(2.0 * cfg.decel_theta * abs(err))), err)
        # the command is in the base frame; rotate by the heading at mid-step so that the
        # map-frame motion matches while turning
        mid = pose.theta + 0.5 * wz * dt
        c, s = math.cos(mid), math.sin(mid)
        cmd = np.array([c * v_map[0] + s * v_map[1], -s * v_map[0] + c * v_map[1], wz])
        return self._limit(cmd, velocity, dt)

    def _limit(self, cmd: np.ndarray, velocity: Sequence[float] | None, dt: float) -> tuple[float, float, float]:
        cfg = self.config
        prev = self._last_cmd if velocity is None else np.asarray(velocity, dtype=float)
        # acceleration: the (vx, vy) change as a vector, the turn rate separately
        dv = cmd[:2] - prev[:2]
        max_dv = cfg.max_acc_xy * dt
        ndv = float(np.linalg.norm(dv))
        if ndv > max_dv:
            dv *= max_dv / ndv
        v = prev[:2] + dv
        nv = float(np.linalg.norm(v))
        if nv > cfg.max_vel_xy:
            v *= cfg.max_vel_xy / nv
        w = prev[2] + float(np.clip(cmd[2] - prev[2], -cfg.max_acc_theta * dt, cfg.max_acc_theta * dt))
        w = float(np.clip(w, -cfg.max_vel_theta, cfg.max_vel_theta))
        self._last_cmd = np.array([v[0], v[1], w])
        return float(v[0]), float(v[1]), w

    # -------------------------------------------------------------------- status
    def done(self, pose: Pose2D) -> bool:
        """At the goal within ``pos_tol`` and, where a heading is asked for, ``heading_tol``."""
        if float(np.hypot(pose.x - self.path.goal[0], pose.y - self.path.goal[1])) > self.config.pos_tol:
            return False
        heading = self._goal_heading(pose)
        return heading is None or abs(wrap_angle(heading - pose.theta)) <= self.config.heading_tol

    def blocked_ahead(self, blocked: np.ndarray, resolution: float, origin_xy: Sequence[float], *,
                      horizon: float = 1.5, ignore_within: float = 0.0) -> bool:
        """Whether the next ``horizon`` metres of the path cross a blocked cell of a (new) grid.

        The escape leg at the path's start is skipped, and so are points within
        ``ignore_within`` metres of the progress point (a robot inside fresh inflation around
        itself should not stop for that). True means: replan.
        """
        grid = _Grid(blocked, resolution, origin_xy)
        s0 = max(self.progress, self.path.escape_length) + ignore_within
        s1 = min(self.progress + horizon, self._length)
        if s1 <= s0:
            return False
        samples = np.array([self.path.point_at(s) for s in np.arange(s0, s1, 0.5 * resolution)] +
                           [self.path.point_at(s1)])
        return bool(np.any(grid.blocked_at(samples)))
