"""Base placement: the best (base pose, grasp) pair from the inverse reachability map.

For each grasp (and, by default, the same grasp turned half a turn about its approach, which a
parallel hand holds just as well), the inverse map proposes base poses on the floor
(:meth:`ReachabilityMap.base_poses_for_target`: only cells consistent with the grasp's height,
roll and pitch). They are filtered -- distance of the base from the object, the footprint's
collision on the occupancy grid -- and scored:

``score = w_reach * reach + w_grasp * grasp_score - w_path * path_cost``

with ``reach = 0.5 * manip_max / map_max_manip + 0.5 * log(1 + count) / log(1 + map_max_count)``
(how well and how robustly the arm reaches there), the grasp's score, and the path cost (metres:
straight-line distance from the robot, or the value of a distance field if one is given).
Everything is vectorised over all proposals of all grasps at once.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field

import numpy as np

from capermoma_bt.grasping.candidates import GraspCandidate
from capermoma_bt.reachability.reachability_map import SAMPLED_JOINTS, ReachabilityMap
from capermoma_bt.robot.hsrb_model import BASE_RADIUS
from capermoma_bt.robot.interface import Pose2D

REASON_NO_GRASPS = "no_grasps"
REASON_UNREACHABLE = "no_reachable_base_pose"  # no map cell matches any grasp's height/roll/pitch
REASON_DISTANCE = "all_base_poses_outside_distance_band"
REASON_COLLISION = "all_base_poses_in_collision"


@dataclass(frozen=True)
class PlacementWeights:
    """Weights of the placement score (see the module's docstring)."""

    reach: float = 1.0
    grasp: float = 1.0
    path: float = 0.3


@dataclass(frozen=True, eq=False)
class PlacementChoice:
    """One scored (base pose, grasp) pair; unpacks as ``base, grasp, score``.

    Attributes:
        base: Base pose on the floor (map frame).
        grasp: The grasp (possibly the flipped twin of an input grasp, see ``details['flipped']``).
        score: Placement score, higher is better.
        grasp_index: Index of the grasp in the input list.
        reach: The reachability term in [0, 1].
        path_cost: Path cost in metres.
        arm_seed: Arm joint values of the map cell's best sample: a seed for IK.
    """

    base: Pose2D
    grasp: GraspCandidate
    score: float
    grasp_index: int
    reach: float
    path_cost: float
    arm_seed: dict[str, float] = field(default_factory=dict)

    def __iter__(self) -> Iterator:
        return iter((self.base, self.grasp, self.score))


@dataclass(frozen=True)
class PlacementResult:
    """The best pair, the ranked alternatives and, when there is none, why.

    Attributes:
        best: The best choice or ``None``.
        ranked: Up to ``max_ranked`` choices, best first (distinct base cells).
        reason: ``None`` on success, else one of the ``REASON_*`` constants.
        stats: Proposal counts through the filters.
    """

    best: PlacementChoice | None
    ranked: list[PlacementChoice]
    reason: str | None
    stats: dict[str, int]


def _square_offsets(radius_cells: int) -> np.ndarray:
    di, dj = np.mgrid[-radius_cells : radius_cells + 1, -radius_cells : radius_cells + 1]
    return np.column_stack([di.ravel(), dj.ravel()])


def footprint_free(
    xy: np.ndarray,
    blocked: np.ndarray,
    resolution: float,
    origin_xy: Sequence[float],
    *,
    footprint_radius: float | None,
    outside_is_blocked: bool = True,
) -> np.ndarray:
    """Whether a round footprint at each ``xy`` ``(N, 2)`` is free on a grid.

    ``blocked[row, col]`` is indexed ``row = floor((y - oy) / res)``, ``col = floor((x - ox) / res)``.
    With ``footprint_radius=None`` the grid is taken as already inflated by the footprint and only
    the centre cell is tested; otherwise every cell that the disk of that radius around the exact
    position touches (nearest point of the cell within the radius) is: conservative, no
    discretisation gap.
    """
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    h, w = blocked.shape
    col = np.floor((xy[:, 0] - origin_xy[0]) / resolution).astype(np.int64)
    row = np.floor((xy[:, 1] - origin_xy[1]) / resolution).astype(np.int64)
    if footprint_radius is None:
        rr, cc = row[:, None], col[:, None]
        touches = np.ones(rr.shape, dtype=bool)
    else:
        stencil = _square_offsets(int(np.ceil(footprint_radius / resolution)))
        rr = row[:, None] + stencil[None, :, 1]
        cc = col[:, None] + stencil[None, :, 0]
        x0 = origin_xy[0] + cc * resolution
        y0 = origin_xy[1] + rr * resolution
        dx = np.maximum(np.maximum(x0 - xy[:, :1], 0.0), xy[:, :1] - (x0 + resolution))
        dy = np.maximum(np.maximum(y0 - xy[:, 1:], 0.0), xy[:, 1:] - (y0 + resolution))
        touches = dx * dx + dy * dy <= footprint_radius**2
    inside = (rr >= 0) & (rr < h) & (cc >= 0) & (cc < w)
    hit = np.zeros(rr.shape, dtype=bool)
    sel = inside & touches
    hit[sel] = blocked[rr[sel], cc[sel]]
    if outside_is_blocked:
        hit |= ~inside & touches
    return np.asarray(~hit.any(axis=1))  # (N,): hit is (N, stencil)


def place_base(
    grasps: Sequence[GraspCandidate],
    inverse_map: ReachabilityMap,
    blocked: np.ndarray,
    resolution: float,
    origin_xy: Sequence[float],
    robot_xy: Sequence[float],
    *,
    target_xyz: Sequence[float],
    min_dist: float = 0.25,
    max_dist: float = 1.0,
    footprint_radius: float | None = BASE_RADIUS + 0.03,
    weights: PlacementWeights = PlacementWeights(),
    distance_field: np.ndarray | None = None,
    consider_flipped: bool = True,
    floor_z: float = 0.0,
    outside_is_blocked: bool = True,
    max_ranked: int = 20,
) -> PlacementResult:
    """The best (base pose, grasp) pair for a set of grasps.

    Args:
        grasps: Grasp candidates (map frame), e.g. the top 10 of :func:`synthesize_grasps`.
        inverse_map: The reachability map (its inverse index is used).
        blocked: ``(H, W)`` bool occupancy of the floor, row = y, col = x (see :func:`footprint_free`).
        resolution: Grid cell size (m).
        origin_xy: Map coordinates of the grid's cell (0, 0) corner.
        robot_xy: The robot's current position (for the path cost).
        target_xyz: The object's position: base poses must lie within [min_dist, max_dist] of it (xy).
        min_dist / max_dist: The distance band (m).
        footprint_radius: Radius checked around each base pose; ``None`` when ``blocked`` is
            already inflated by the footprint.
        weights: Score weights.
        distance_field: Optional ``(H, W)`` path cost (m) from the robot on the same grid (e.g. a
            Dijkstra distance); ``inf`` marks unreachable cells. Default: straight-line distance.
        consider_flipped: Also try each grasp turned half a turn about its approach.
        floor_z: Height of the floor the base stands on.
        outside_is_blocked: Poses off the grid count as blocked.
        max_ranked: Length of ``ranked``.
    """
    stats = {"grasps": len(grasps), "proposals": 0, "in_band": 0, "free": 0}
    if not grasps:
        return PlacementResult(None, [], REASON_NO_GRASPS, stats)
    variants: list[tuple[int, GraspCandidate]] = []
    for i, g in enumerate(grasps):
        variants.append((i, g))
        if consider_flipped:
            variants.append((i, g.flipped()))
    bases, cells, owner = [], [], []
    for v, (_, g) in enumerate(variants):
        b, c = inverse_map.base_poses_for_target(g.pose, floor_z=floor_z)
        if len(c):
            bases.append(b)
            cells.append(c)
            owner.append(np.full(len(c), v, dtype=np.int64))
    if not bases:
        return PlacementResult(None, [], REASON_UNREACHABLE, stats)
    base = np.concatenate(bases)
    cell = np.concatenate(cells)
    var = np.concatenate(owner)
    stats["proposals"] = int(len(base))
    d = np.hypot(base[:, 0] - target_xyz[0], base[:, 1] - target_xyz[1])
    band = (d >= min_dist) & (d <= max_dist)
    stats["in_band"] = int(band.sum())
    if not band.any():
        return PlacementResult(None, [], REASON_DISTANCE, stats)
    base, cell, var = base[band], cell[band], var[band]
    free = footprint_free(
        base[:, :2],
        np.asarray(blocked, dtype=bool),
        resolution,
        origin_xy,
        footprint_radius=footprint_radius,
        outside_is_blocked=outside_is_blocked,
    )
    if distance_field is not None:
        h, w = distance_field.shape
        col = np.clip(np.floor((base[:, 0] - origin_xy[0]) / resolution).astype(int), 0, w - 1)
        row = np.clip(np.floor((base[:, 1] - origin_xy[1]) / resolution).astype(int), 0, h - 1)
        path = np.asarray(distance_field, dtype=float)[row, col]
        free &= np.isfinite(path)
    else:
        path = np.hypot(base[:, 0] - robot_xy[0], base[:, 1] - robot_xy[1])
    stats["free"] = int(free.sum())
    if not free.any():
        return PlacementResult(None, [], REASON_COLLISION, stats)
    base, cell, var, path = base[free], cell[free], var[free], path[free]
    max_manip = float(inverse_map.manip_max.max()) or 1.0
    max_count = float(inverse_map.counts.max())
    reach = 0.5 * inverse_map.manip_max[cell] / max_manip + 0.5 * np.log1p(inverse_map.counts[cell]) / np.log1p(
        max_count
    )
    grasp_score = np.array([variants[v][1].score for v in range(len(variants))])[var]
    score = weights.reach * reach + weights.grasp * grasp_score - weights.path * path
    order = np.argsort(-score, kind="stable")
    ranked: list[PlacementChoice] = []
    seen: set[tuple[int, int, int]] = set()
    for k in order:
        # distinct base cells (5 cm, 22.5 deg) so the alternatives are real alternatives
        key = (int(np.floor(base[k, 0] / 0.05)), int(np.floor(base[k, 1] / 0.05)), int(np.rint(base[k, 2] / 0.39)))
        if key in seen:
            continue
        seen.add(key)
        gi, g = variants[var[k]]
        q = inverse_map.best_q[cell[k]].astype(float)
        seed = dict(zip(SAMPLED_JOINTS, q.tolist(), strict=False))
        seed["torso_lift_joint"] = 0.5 * seed["arm_lift_joint"]
        ranked.append(
            PlacementChoice(
                Pose2D(float(base[k, 0]), float(base[k, 1]), float(base[k, 2])),
                g,
                float(score[k]),
                gi,
                float(reach[k]),
                float(path[k]),
                seed,
            )
        )
        if len(ranked) >= max_ranked:
            break
    return PlacementResult(ranked[0], ranked, None, stats)
