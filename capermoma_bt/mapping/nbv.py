"""Next-best-view base goals for exploration (thesis section 4.2.2, after Open3DExplorer).

Candidates are reachable free cells near frontiers; each is scored by

    utility = gain * exp(-lambda * cost)

the trade-off of Bircher et al.'s receding-horizon NBV planner that Open3DExplorer (Wang et al.,
the thesis' [14]) also uses: ``gain`` is the unknown area (m^2) a view from the candidate would see,
``cost`` the path length (m) from the robot through the inflated grid. ``lambda`` (default
0.25 / m) sets how far the robot is willing to drive for more area: a view 4 m away must promise
e^1 = 2.7 times the area of one at the robot's position.

Gain: ``n_rays`` rays are cast from the candidate over 360 deg, sampled every cell up to
``sensor_range``; a ray stops at the first occupied cell. Each unknown sample adds its area
element ``r * dr * dtheta`` (rays fan out, so far cells stand for more area). The candidate's
heading is the centre of the ``fov``-wide window of rays with the largest sum: the robot faces the
unknown; ``gain`` is that window's sum.

Object-targeted gain (the thesis' future work): an optional ``interest`` grid of weights (e.g.
table-height surfaces seen by the depth camera, where the target may stand, minus those already
inspected) adds ``interest_weight * sum(interest)`` over the cells the rays reach, the first
occupied cell (the surface) included, summed over the ray samples that reach them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from capermoma_bt.geometry import wrap_angle
from capermoma_bt.lazy_modules import lazy_module
from capermoma_bt.mapping.costfield import distance_field
from capermoma_bt.mapping.frontiers import Frontier, find_frontiers
from capermoma_bt.mapping.occupancy import NAV_INFLATION, NAV_ROBOT_RADIUS, inflate_mask
from capermoma_bt.robot.interface import Pose2D

cv2 = lazy_module("cv2")


@dataclass(frozen=True, eq=False)
class NBVResult:
    """The chosen view and what it was chosen from.

    Attributes:
        goal: Base pose to drive to, facing the unknown.
        gain: Its information gain (m^2 of unknown area, plus any interest term).
        cost: Path length from the robot (m).
        utility: ``gain * exp(-lambda * cost)``.
        frontier: The frontier cluster whose neighbourhood the goal was sampled from.
        frontiers: All frontier clusters found.
        candidates: ``(N, 3)`` evaluated candidates ``(x, y, heading)``.
        utilities: ``(N,)`` their utilities.
    """

    goal: Pose2D
    gain: float
    cost: float
    utility: float
    frontier: Frontier
    frontiers: list[Frontier] = field(repr=False)
    candidates: np.ndarray = field(repr=False)
    utilities: np.ndarray = field(repr=False)


def ray_gains(
    occupied: np.ndarray,
    unknown: np.ndarray,
    resolution: float,
    origin,
    positions_xy: np.ndarray,
    n_rays: int = 72,
    sensor_range: float = 4.0,
    interest: np.ndarray | None = None,
    countable: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Per-ray unknown area (m^2) and interest sums, both ``(C, n_rays)``, from each position.

    Rays are sampled every ``resolution`` from half a cell out and stop at (and include) the
    first occupied cell; samples outside the grid count as unknown (never observed) and do not
    stop the ray. With ``countable`` (a bool grid), the gain counts those cells instead of the
    unknown ones, occupied cells included: the object search counts surfaces the camera has not
    seen yet (a table top is occupied, and worth looking at).
    """
    origin = np.asarray(origin, float)
    step = resolution
    n_samples = max(1, int(sensor_range / step))
    t = ((np.arange(n_samples) + 0.5) * step).astype(np.float32)  # (S,)
    theta = np.arange(n_rays) * (2 * math.pi / n_rays)
    # One gather from a state image padded with unknown cells by the sensor range.
    pad = n_samples + 1
    if countable is None:
        state = np.pad(np.where(occupied, 2, np.where(unknown, 1, 0)).astype(np.uint8), pad, constant_values=1)
    else:  # bit 1: stops the ray; bit 0: counts
        state = np.pad((occupied.astype(np.uint8) << 1) | countable.astype(np.uint8), pad, constant_values=1)
    rows_p, cols_p = state.shape
    pos = np.asarray(positions_xy, float)
    c0 = (pos[:, 0] - origin[0]) / resolution + pad  # (C,) fractional cells
    r0 = (pos[:, 1] - origin[1]) / resolution + pad
    dc = (np.cos(theta)[:, None] * t[None, :] / resolution).astype(np.float32)  # (R, S)
    dr = (np.sin(theta)[:, None] * t[None, :] / resolution).astype(np.float32)
    col = np.floor(c0[:, None, None].astype(np.float32) + dc[None]).astype(np.int32)
    row = np.floor(r0[:, None, None].astype(np.float32) + dr[None]).astype(np.int32)
    np.clip(col, 0, cols_p - 1, out=col)
    np.clip(row, 0, rows_p - 1, out=row)
    flat = row * cols_p + col  # (C, R, S)
    s = state.reshape(-1)[flat]
    occ = (s & 2) > 0 if countable is not None else s == 2
    # Samples up to and including the first occupied one are seen.
    seen = np.ones_like(occ)
    seen[..., 1:] = ~np.maximum.accumulate(occ, axis=-1)[..., :-1]
    area = (t * step * (2 * math.pi / n_rays)).astype(np.float32)  # r dr dtheta
    counts = ((s & 1) > 0) if countable is not None else (s == 1)
    gain = (counts & seen) @ area
    if interest is None:
        return gain.astype(float), np.zeros(gain.shape)
    weights = np.pad(np.asarray(interest, np.float32), pad).reshape(-1)[flat]
    return gain.astype(float), (weights * seen).sum(axis=-1).astype(float)


def best_heading(per_ray: np.ndarray, fov: float) -> tuple[np.ndarray, np.ndarray]:
    """For each row of per-ray values, the best ``fov`` window's centre angle and its sum."""
    n_rays = per_ray.shape[-1]
    width = max(1, min(n_rays, int(round(fov / (2 * math.pi) * n_rays))))
    # Circular window sums via a cumulative sum over the rays repeated once.
    ext = np.concatenate([per_ray, per_ray[:, : width - 1]], axis=1)
    csum = np.concatenate([np.zeros((per_ray.shape[0], 1)), np.cumsum(ext, axis=1)], axis=1)
    window = csum[:, width : width + n_rays] - csum[:, :n_rays]
    start = np.argmax(window, axis=1)
    centre = (start + (width - 1) / 2.0) * (2 * math.pi / n_rays)
    heading = wrap_angle(centre)
    return heading, window[np.arange(len(start)), start]


def next_best_view(
    grid,
    robot_pose: Pose2D,
    rng: np.random.Generator,
    *,
    n_candidates: int = 48,
    candidate_radius: float = 1.2,
    min_goal_distance: float = 0.5,
    lam: float = 0.25,
    sensor_range: float = 4.0,
    fov: float = math.radians(120.0),
    n_rays: int = 72,
    min_frontier_size: int = 5,
    robot_radius: float = NAV_ROBOT_RADIUS,
    inflation: float = NAV_INFLATION,
    interest: np.ndarray | None = None,
    interest_weight: float = 0.0,
    unseen: np.ndarray | None = None,
    diagnostics: dict | None = None,
) -> NBVResult | None:
    """The next-best-view base goal, or ``None`` when no frontier is left (or none is reachable).

    Args:
        grid: An :class:`~capermoma_bt.mapping.occupancy.OccupancyGrid`.
        robot_pose: The robot's base pose.
        rng: Generator for the candidate subsample.
        n_candidates: Random candidates drawn (plus, per frontier, the reachable cell nearest its
            centroid, so every frontier is considered).
        candidate_radius: Candidates lie within this distance (m) of a frontier cell.
        min_goal_distance: Candidates nearer the robot than this (m) are skipped.
        lam: Path cost weight lambda (1/m).
        sensor_range: Range (m) of the rays of the gain.
        fov: Field of view (rad) the gain is summed over (the head can pan, so wider than the
            camera's 62 deg).
        n_rays: Rays over 360 deg.
        min_frontier_size: Smaller frontier clusters are ignored.
        robot_radius, inflation: Obstacles are inflated by their sum for reachability.
        interest: Optional per-cell weights of the object-targeted gain (grid's shape).
        interest_weight: Weight of the interest term (0 disables it).
        unseen: Optional object-search layer (grid's shape): cells no camera image has covered
            yet within detection range. When given, frontiers are the seen free cells next to
            unseen ones, and the gain counts unseen cells (table tops included) instead of cells
            unknown to the occupancy grid: the laser maps a room long before the camera has
            looked at everything in it.
        diagnostics: If given, filled with ``reason`` (why None) and counts.
    """
    diag = diagnostics if diagnostics is not None else {}
    free, unknown, occupied = grid.free(), grid.unknown(), grid.occupied()
    res, origin = grid.resolution, grid.origin
    if unseen is not None:
        frontiers = find_frontiers(free & ~unseen, unseen, res, origin, min_frontier_size)
    else:
        frontiers = find_frontiers(free, unknown, res, origin, min_frontier_size)
    diag["frontiers"] = len(frontiers)
    if not frontiers:
        diag["reason"] = "no frontier left"
        return None
    passable = free & ~inflate_mask(occupied, robot_radius + inflation, res)
    robot_rc = grid.world_to_cell(np.array([robot_pose.x, robot_pose.y]))
    cost = distance_field(passable, robot_rc, res, start_search_m=robot_radius + inflation + res)
    reachable = np.isfinite(cost)
    fmask = np.zeros(free.shape, np.uint8)
    for f in frontiers:
        fmask[f.cells[:, 0], f.cells[:, 1]] = 1
    dist_to_frontier = cv2.distanceTransform(1 - fmask, cv2.DIST_L2, 5) * res
    near = reachable & (dist_to_frontier <= candidate_radius)
    rr, cc = np.nonzero(near)
    centres = grid.cell_to_world(np.stack([rr, cc], axis=1)) if rr.size else np.zeros((0, 2))
    away = np.hypot(centres[:, 0] - robot_pose.x, centres[:, 1] - robot_pose.y) >= min_goal_distance
    rr, cc, centres = rr[away], cc[away], centres[away]
    diag["reachable_candidates"] = int(rr.size)
    if rr.size == 0:
        diag["reason"] = f"{len(frontiers)} frontier(s) but no reachable free cell near one"
        return None
    chosen = set(rng.choice(rr.size, size=min(n_candidates, rr.size), replace=False).tolist())
    # Per frontier, the candidate nearest its centroid; remember which frontier each belongs to.
    owner: dict[int, int] = {}
    for fi, f in enumerate(frontiers):
        i = int(np.argmin(np.hypot(centres[:, 0] - f.centroid[0], centres[:, 1] - f.centroid[1])))
        chosen.add(i)
        owner.setdefault(i, fi)
    idx = np.array(sorted(chosen))
    pos = centres[idx]
    gains_r, interest_r = ray_gains(
        occupied, unknown, res, origin, pos, n_rays, sensor_range, interest, countable=unseen
    )
    per_ray = gains_r + interest_weight * interest_r
    heading, gain = best_heading(per_ray, fov)
    path_cost = cost[rr[idx], cc[idx]]
    utility = gain * np.exp(-lam * path_cost)
    best = int(np.argmax(utility))
    diag["candidates"] = int(idx.size)
    if not utility[best] > 0:
        diag["reason"] = "no candidate view sees anything unknown"
        return None
    owner_fi = owner.get(int(idx[best]))
    if owner_fi is None:
        fdist = [float(np.min(np.hypot(*(grid.cell_to_world(f.cells) - pos[best]).T))) for f in frontiers]
        owner_fi = int(np.argmin(fdist))
    goal = Pose2D(float(pos[best, 0]), float(pos[best, 1]), float(heading[best]))
    diag["reason"] = ""
    return NBVResult(
        goal,
        float(gain[best]),
        float(path_cost[best]),
        float(utility[best]),
        frontiers[owner_fi],
        frontiers,
        np.column_stack([pos, heading]),
        utility,
    )
