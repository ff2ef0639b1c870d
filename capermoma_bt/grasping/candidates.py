"""6-DOF grasp synthesis after GPD (Gualtieri, ten Pas et al.): our own implementation.

Steps (see ``docs/grasping.md``):

1. sample points on the target's cloud (``rng``);
2. a local frame at each sample from its neighbourhood's normals (normal, curvature axis);
3. the *hand search*: palm orientations ``R0 @ Rx(phi) @ Rz(psi)`` (rotations about the
   curvature axis, then about the approach) and offsets along the approach; for each, the
   object points in the closing region, the hand re-centred on them along the closing axis,
   and a collision check of the fingers, palm, wrist and the approach corridor against the
   scene *and* object points (a KD-tree gives each sample's neighbourhood, the rest is box
   tests in the palm frame);
4. the antipodal test: the contacts' outward normals on each finger lie within the friction
   cone (half-angle ``atan(mu)``) of the closing axis;
5. a score (a :class:`~capermoma_bt.grasping.scoring.GraspScorer`, analytic by default),
   near-duplicate suppression, the top ``K``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from capermoma_bt.grasping.hand import HSR_HAND, HandGeometry
from capermoma_bt.grasping.local_frames import estimate_normals, hand_base_rotations, local_frames, rot_x, rot_z
from capermoma_bt.grasping.scoring import AntipodalScorer, GraspScorer
from capermoma_bt.lazy_modules import lazy_module

spatial = lazy_module("scipy.spatial")  # cKDTree; scipy.spatial is slow to import

#: Reasons :class:`GraspSynthesisResult` gives for an empty result.
REASON_TOO_FEW_POINTS = "too_few_points"
REASON_NO_COLLISION_FREE = "no_collision_free_candidate"
REASON_NO_ANTIPODAL = "no_antipodal_candidate"
REASON_CONSTRAINED_OUT = "all_candidates_violate_approach_constraints"


@dataclass(frozen=True, eq=False)
class GraspCandidate:
    """One grasp: where the palm goes and how well it holds.

    Attributes:
        pose: 4x4 pose of ``hand_palm_link`` in the map frame at the grasp (z = approach,
            y = closing axis).
        width: Opening the object needs between the fingertips (m), margin included.
        score: The scorer's value, higher is better.
        approach: Unit approach direction in the map frame (= ``pose[:3, 2]``).
        antipodal_quality: 0..1, share of the contacts inside the friction cone.
        details: The features the scorer saw plus ``center_depth`` (distance of the closing
            region's centre in front of the palm) and ``sample_index``.
    """

    pose: np.ndarray
    width: float
    score: float
    approach: np.ndarray
    antipodal_quality: float
    details: Mapping[str, float] = field(default_factory=dict)

    @property
    def position(self) -> np.ndarray:
        """Palm origin (3,) in the map frame."""
        return self.pose[:3, 3]

    @property
    def closing_axis(self) -> np.ndarray:
        """Unit closing direction (3,) in the map frame."""
        return self.pose[:3, 1]

    @property
    def center(self) -> np.ndarray:
        """Centre of the closing region (between the finger pads), map frame."""
        return self.pose[:3, 3] + self.pose[:3, 2] * float(self.details.get("center_depth", 0.0))

    def pregrasp_pose(self, distance: float = 0.1) -> np.ndarray:
        """The palm pose ``distance`` back along the approach (for a straight-line approach)."""
        out = self.pose.copy()
        out[:3, 3] -= distance * self.pose[:3, 2]
        return out

    def flipped(self) -> GraspCandidate:
        """The same grasp with the hand turned half a turn about the approach (fingers swapped)."""
        pose = self.pose.copy()
        pose[:3, 0] *= -1.0
        pose[:3, 1] *= -1.0
        details = dict(self.details)
        details["flipped"] = 1.0 - float(details.get("flipped", 0.0))
        return GraspCandidate(pose, self.width, self.score, self.approach.copy(), self.antipodal_quality, details)


@dataclass(frozen=True)
class GraspSynthesisResult:
    """Candidates, best first, and why there are none when the list is empty.

    Attributes:
        candidates: The top ``K`` candidates, best first.
        reason: ``None`` when there are candidates, else one of the ``REASON_*`` constants.
        stats: Counts of the pipeline's stages (samples, hands, collision-free, antipodal, ...).
    """

    candidates: list[GraspCandidate]
    reason: str | None
    stats: Mapping[str, int]

    def __bool__(self) -> bool:
        return bool(self.candidates)


class ApproachConstraint(Protocol):
    """A rule on palm poses; ``allows`` is vectorised over ``(N, 4, 4)`` poses."""

    def allows(self, poses: np.ndarray, hand: HandGeometry, widths: np.ndarray) -> np.ndarray:
        """Boolean ``(N,)``: which poses the rule accepts."""


@dataclass(frozen=True)
class AboveSurface:
    """Every corner of the hand's solids (at the pre-grasp opening) stays above a horizontal surface.

    This rejects approaches from below the table, which a point-based collision check cannot see
    (the table's cloud is only its top face).
    """

    height: float
    clearance: float = 0.002

    def allows(self, poses: np.ndarray, hand: HandGeometry, widths: np.ndarray) -> np.ndarray:
        boxes = hand.collision_boxes()  # (K, 2, 3)
        sel = np.array(np.meshgrid([0, 1], [0, 1], [0, 1], indexing="ij")).reshape(3, -1).T  # (8, 3)
        corners = np.stack([boxes[:, sel[:, i], i] for i in range(3)], axis=-1).reshape(-1, 3)
        z = np.einsum("nj,cj->nc", poses[:, 2, :3], corners) + poses[:, 2, 3][:, None]
        return z.min(axis=1) >= self.height + self.clearance


@dataclass(frozen=True)
class ApproachCone:
    """The approach lies within ``max_angle`` (rad) of ``direction`` (e.g. from above: (0, 0, -1))."""

    direction: tuple[float, float, float]
    max_angle: float

    def allows(self, poses: np.ndarray, hand: HandGeometry, widths: np.ndarray) -> np.ndarray:
        d = np.asarray(self.direction, dtype=float)
        d = d / np.linalg.norm(d)
        return poses[:, :3, 2] @ d >= np.cos(self.max_angle) - 1e-12


@dataclass(frozen=True)
class SynthesisParameters:
    """Knobs of the hand search (defaults suit household objects 3-15 cm across).

    Attributes:
        friction_coefficient: mu of the friction cone (half-angle atan(mu)).
        phi_angles: Rotations about the curvature axis (rad).
        psi_angles: Rotations about the approach (rad).
        offsets: Shifts of the hand along the approach relative to "sample at the pad centre" (m,
            positive = deeper).
        pregrasp_distance: Length of the corridor behind the grasp that must be free (m).
        min_points: Object points needed inside the closing region.
        contact_tolerance: Points within this of the extreme y on each side are contacts (m).
        frame_neighbours: k of the kNN that gives the local frames.
        scene_voxel: Voxel size the scene cloud is thinned to before the checks (m; 0 = off).
        object_exclusion: Scene points this close to an object point count as the object (m).
        dedup_distance: Candidates closer than this (m) with similar axes are duplicates.
        dedup_angle: Angle (rad) under which two candidates' approach and closing axes are similar.
        min_object_points: A cloud with fewer points gives ``too_few_points``.
        require_antipodal: Drop candidates that fail the antipodal test.
    """

    friction_coefficient: float = 0.5
    phi_angles: tuple[float, ...] = tuple(np.linspace(-np.pi / 2, np.pi / 2, 7))
    psi_angles: tuple[float, ...] = (0.0, np.pi / 2)
    offsets: tuple[float, ...] = tuple(np.round(np.arange(-0.04, 0.0401, 0.005), 6))
    pregrasp_distance: float = 0.05
    min_points: int = 6
    contact_tolerance: float = 0.006
    frame_neighbours: int = 20
    scene_voxel: float = 0.005
    object_exclusion: float = 0.004
    dedup_distance: float = 0.01
    dedup_angle: float = np.deg2rad(15.0)
    min_object_points: int = 20
    require_antipodal: bool = True


def _voxel_thin(points: np.ndarray, voxel: float) -> np.ndarray:
    if voxel <= 0.0 or len(points) == 0:
        return points
    keys = np.floor(points / voxel).astype(np.int64)
    _, first = np.unique(keys, axis=0, return_index=True)
    return points[np.sort(first)]


def _masked_min_max(values: np.ndarray, mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    lo = np.where(mask, values, np.inf).min(axis=-1)
    hi = np.where(mask, values, -np.inf).max(axis=-1)
    return lo, hi


def _in_box(x: np.ndarray, y: np.ndarray, z: np.ndarray, box: np.ndarray) -> np.ndarray:
    return (
        (x >= box[0, 0]) & (x <= box[1, 0]) & (y >= box[0, 1]) & (y <= box[1, 1]) & (z >= box[0, 2]) & (z <= box[1, 2])
    )


@dataclass
class _SampleHands:
    poses: list[np.ndarray]
    widths: list[float]
    features: list[dict[str, float]]
    num_free: int
    num_antipodal: int


def _reach_radius(hand: HandGeometry, params: SynthesisParameters, offsets: np.ndarray) -> float:
    """How far from the sample point any part of any searched hand can be."""
    off = float(np.abs(offsets).max()) if len(offsets) else 0.0
    lateral = hand.max_opening + hand.finger_thickness  # the re-centring shifts up to half an opening
    back = hand.closing_center_z + hand.palm_depth + max(params.pregrasp_distance, hand.wrist_length) + off
    front = hand.fingertip_reach - hand.closing_center_z + off
    return float(np.sqrt(lateral**2 + (0.5 * hand.palm_width) ** 2 + max(back, front) ** 2))


def _segments(values: np.ndarray, starts: np.ndarray, ufunc: np.ufunc) -> np.ndarray:
    """``ufunc.reduceat`` over the point axis (0) of a flattened (orientation, point) array."""
    return ufunc.reduceat(values, starts, axis=0)


def _hand_search_one_sample(
    sample: np.ndarray,
    rots: np.ndarray,
    pts_o: np.ndarray,
    nrm_o: np.ndarray,
    pts_s: np.ndarray,
    hand: HandGeometry,
    params: SynthesisParameters,
    offsets: np.ndarray,
) -> _SampleHands:
    """The hand search at one sample point over all orientations ``rots`` and ``offsets``.

    Points are taken to each orientation's palm frame once; only those inside the slab the
    hand can touch (|x| <= half the palm's width) are kept, flattened to one ragged array
    ``(M, D)`` (orientation-major), and reduced per orientation with ``ufunc.reduceat``.
    """
    zc = hand.closing_center_z
    near, far = hand.closing_z
    half_open = 0.5 * hand.max_opening
    t = hand.finger_thickness
    half_fx = 0.5 * hand.finger_width
    half_px = max(0.5 * hand.palm_width, hand.wrist_radius)
    pre = params.pregrasp_distance
    cos_cone = float(np.cos(np.arctan(params.friction_coefficient)))
    num_o = rots.shape[0]
    pts = np.concatenate([pts_o, pts_s])
    is_obj_all = np.concatenate([np.ones(len(pts_o), bool), np.zeros(len(pts_s), bool)])
    ny_all = np.concatenate([nrm_o, np.zeros((len(pts_s), 3))])
    rel = np.matmul((pts - sample)[None], rots)  # (O, P, 3) palm-frame, offset 0
    nloc_y = (ny_all @ rots[:, :, 1].T).T  # (O, P) normal . closing axis
    # palm-frame depth at offset d is rel_z + zc - d; the hand spans [z_back, far]
    z_back = -hand.palm_depth - max(pre, hand.wrist_length)
    depth0 = rel[..., 2] + zc
    relevant = (
        (np.abs(rel[..., 0]) <= half_px)
        & (np.abs(rel[..., 1]) <= hand.max_opening + t)
        & (depth0 >= z_back + float(offsets.min()))
        & (depth0 <= far + float(offsets.max()))
    )
    o_of, p_of = np.nonzero(relevant)
    # one sentinel per orientation, far outside every volume, keeps each segment non-empty
    o_of = np.concatenate([o_of, np.arange(num_o)])
    order = np.argsort(o_of, kind="stable")
    o_of = o_of[order]
    p_full = np.concatenate([p_of, np.full(num_o, -1)])[order]
    sentinel = p_full < 0
    p_safe = np.where(sentinel, 0, p_full)
    x = np.where(sentinel, 1e3, rel[o_of, p_safe, 0])[:, None]
    y = np.where(sentinel, 1e3, rel[o_of, p_safe, 1])[:, None]
    z = np.where(sentinel, 1e3, rel[o_of, p_safe, 2])[:, None] + zc - offsets[None, :]  # (M, D)
    is_obj = (is_obj_all[p_safe] & ~sentinel)[:, None]
    ny = np.where(sentinel, 0.0, nloc_y[o_of, p_safe])[:, None]
    starts = np.searchsorted(o_of, np.arange(num_o))

    ax = np.abs(x)
    in_x = ax <= half_fx
    in_z = (z >= near) & (z <= far)
    inside0 = is_obj & in_x & (np.abs(y) <= half_open) & in_z
    count0 = _segments(inside0.astype(np.int32), starts, np.add)
    ymin0 = _segments(np.where(inside0, y, np.inf), starts, np.minimum)
    ymax0 = _segments(np.where(inside0, y, -np.inf), starts, np.maximum)
    with np.errstate(invalid="ignore"):
        centre = np.where(count0 > 0, 0.5 * (ymin0 + ymax0), 0.0)  # (O, D) sideways re-centring
    yc = y - centre[o_of]
    ay = np.abs(yc)
    inside = is_obj & in_x & (ay <= half_open) & in_z
    count = _segments(inside.astype(np.int32), starts, np.add)
    ymin = _segments(np.where(inside, yc, np.inf), starts, np.minimum)
    ymax = _segments(np.where(inside, yc, -np.inf), starts, np.maximum)
    width = ymax - ymin + 2.0 * hand.width_margin

    fingers = in_x & (ay >= half_open) & (ay <= half_open + t) & (z >= -pre) & (z <= far)
    palm = (ax <= 0.5 * hand.palm_width) & (ay <= half_open + t) & (z >= -hand.palm_depth - pre) & (z < 0.0)
    wrist = (
        (ax <= hand.wrist_radius)
        & (ay <= hand.wrist_radius)
        & (z >= -hand.palm_depth - hand.wrist_length)
        & (z < -hand.palm_depth)
    )
    sweep = ~is_obj & in_x & (ay <= half_open) & (z >= 0.0) & (z <= far)  # closing fingers sweep the gap
    collide = _segments((fingers | palm | wrist | sweep).astype(np.int32), starts, np.add) > 0
    valid = (~collide) & (count >= params.min_points) & (width <= hand.max_opening) & (width >= hand.min_width)
    num_free = int(valid.sum())
    empty = _SampleHands([], [], [], num_free, 0)
    if not valid.any():
        return empty

    tol = params.contact_tolerance
    left = inside & (yc >= ymax[o_of] - tol)
    right = inside & (yc <= ymin[o_of] + tol)
    n_left = np.maximum(_segments(left.astype(np.int32), starts, np.add), 1)
    n_right = np.maximum(_segments(right.astype(np.int32), starts, np.add), 1)
    left_ok = _segments((left & (ny >= cos_cone)).astype(np.int32), starts, np.add) / n_left
    right_ok = _segments((right & (ny <= -cos_cone)).astype(np.int32), starts, np.add) / n_right
    antipodal_ok = (left_ok > 0) & (right_ok > 0)
    quality = np.where(antipodal_ok, 0.5 * (left_ok + right_ok), 0.0)
    cos_mean = 0.5 * (
        _segments(np.where(left, ny, 0.0), starts, np.add) / n_left
        - _segments(np.where(right, ny, 0.0), starts, np.add) / n_right
    )
    # contact depth: mean over the contacts weighted by how squarely they face the finger
    # (ny^8), so a curved surface counts where it is widest, not where the region cuts it
    weight = np.where(left | right, ny**8, 0.0)
    contact_depth = _segments(weight * z, starts, np.add) / np.maximum(_segments(weight, starts, np.add), 1e-12)
    depth_error = np.abs(contact_depth - zc)
    if params.require_antipodal:
        valid &= antipodal_ok
    num_antipodal = int((valid & antipodal_ok).sum())
    if not valid.any():
        return _SampleHands([], [], [], num_free, num_antipodal)
    # per orientation: the offset that puts the contacts nearest the pad centre (ties: deeper)
    cost = np.where(valid, depth_error - 1e-6 * offsets[None, :], np.inf)
    best_d = cost.argmin(axis=1)
    out = _SampleHands([], [], [], num_free, num_antipodal)
    for o in np.flatnonzero(np.isfinite(cost[np.arange(num_o), best_d])):
        d = best_d[o]
        rot = rots[o]
        pose = np.eye(4)
        pose[:3, :3] = rot
        pose[:3, 3] = sample + rot[:, 2] * (offsets[d] - zc) + rot[:, 1] * centre[o, d]
        out.poses.append(pose)
        out.widths.append(float(width[o, d]))
        out.features.append(
            {
                "antipodal_quality": float(quality[o, d]),
                "antipodal_cos": float(cos_mean[o, d]),
                "num_points": float(count[o, d]),
                "width": float(width[o, d]),
                "max_opening": hand.max_opening,
                "depth_error": float(depth_error[o, d]),
                "finger_depth": hand.finger_depth,
                "approach_z": float(rot[2, 2]),
                "lateral_offset": float(abs(0.5 * (ymin[o, d] + ymax[o, d]))),
                "center_depth": zc,
            }
        )
    return out


def _validate_cloud(name: str, array: np.ndarray | None) -> np.ndarray:
    if array is None:
        return np.zeros((0, 3))
    arr = np.asarray(array, dtype=float)
    if arr.size == 0:
        return np.zeros((0, 3))
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"{name} must have shape (N, 3), got {arr.shape}")
    return arr


def synthesize_grasps_detailed(
    object_points: np.ndarray,
    object_normals: np.ndarray | None,
    scene_points: np.ndarray | None,
    *,
    rng: np.random.Generator,
    num_samples: int = 200,
    top_k: int = 10,
    hand: HandGeometry = HSR_HAND,
    scorer: GraspScorer | None = None,
    approach_constraints: Sequence[ApproachConstraint] | None = None,
    params: SynthesisParameters = SynthesisParameters(),
) -> GraspSynthesisResult:
    """Grasp candidates on a target cloud, best first, with the reason when there are none.

    Args:
        object_points: ``(N, 3)`` target points, map frame.
        object_normals: ``(N, 3)`` outward unit normals, or ``None`` to estimate them (PCA,
            oriented away from the centroid).
        scene_points: ``(M, 3)`` everything else (table, neighbours); it may include the
            target's points, which are recognised and dropped. ``None``: no scene.
        rng: The random generator that picks the sample points.
        num_samples: Sample points on the target (GPD's "num_samples").
        top_k: How many candidates to return.
        hand: The hand's geometry.
        scorer: Scores the candidates' features; default :class:`AntipodalScorer`.
        approach_constraints: Rules every returned pose satisfies (e.g. :class:`AboveSurface`).
        params: The hand search's parameters.

    Returns:
        A :class:`GraspSynthesisResult`; ``reason`` says why ``candidates`` is empty.
    """
    obj = _validate_cloud("object_points", object_points)
    finite = np.all(np.isfinite(obj), axis=1)
    obj = obj[finite]
    stats: dict[str, int] = {"object_points": int(len(obj))}
    if len(obj) < params.min_object_points:
        return GraspSynthesisResult([], REASON_TOO_FEW_POINTS, stats)
    obj_tree = spatial.cKDTree(obj)
    if object_normals is None:
        normals = estimate_normals(obj, tree=obj_tree)
    else:
        normals = np.asarray(object_normals, dtype=float)[finite]
        normals = normals / np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-12)
    scene = _validate_cloud("scene_points", scene_points)
    scene = scene[np.all(np.isfinite(scene), axis=1)]
    if len(scene):
        # crop to the object's surroundings, drop the object's own points, thin out
        lo = obj.min(axis=0) - 0.3
        hi = obj.max(axis=0) + 0.3
        scene = scene[np.all((scene >= lo) & (scene <= hi), axis=1)]
        if len(scene):
            dist, _ = obj_tree.query(scene, k=1, distance_upper_bound=params.object_exclusion)
            scene = scene[~np.isfinite(dist)]
        scene = _voxel_thin(scene, params.scene_voxel)
    stats["scene_points"] = int(len(scene))
    scene_tree = spatial.cKDTree(scene) if len(scene) else None
    scorer = scorer or AntipodalScorer()

    num = min(num_samples, len(obj))
    sample_idx = np.sort(rng.choice(len(obj), size=num, replace=False))
    frames = local_frames(obj, normals, sample_idx, k=params.frame_neighbours, tree=obj_tree)
    base_rot = hand_base_rotations(frames)  # (S, 3, 3)
    phi = np.asarray(params.phi_angles, dtype=float)
    psi = np.asarray(params.psi_angles, dtype=float)
    local_rot = np.einsum("pij,qjk->pqik", rot_x(phi), rot_z(psi)).reshape(-1, 3, 3)  # (O, 3, 3)
    offsets = np.asarray(params.offsets, dtype=float)  # (D,)
    poses: list[np.ndarray] = []
    widths: list[float] = []
    feats: list[dict[str, float]] = []
    n_hands = n_free = n_antipodal = 0
    reach_radius = _reach_radius(hand, params, offsets)
    obj_nb = obj_tree.query_ball_point(obj[sample_idx], r=reach_radius)
    scene_nb = scene_tree.query_ball_point(obj[sample_idx], r=reach_radius) if scene_tree else None
    for s, sidx in enumerate(sample_idx):
        o_idx = np.asarray(obj_nb[s], dtype=int)
        s_idx = np.asarray(scene_nb[s], dtype=int) if scene_nb is not None else np.zeros(0, dtype=int)
        rots = np.einsum("ij,ojk->oik", base_rot[s], local_rot)  # (O, 3, 3) palm axes in map
        found = _hand_search_one_sample(
            obj[sidx], rots, obj[o_idx], normals[o_idx], scene[s_idx], hand, params, offsets
        )
        n_hands += rots.shape[0] * len(offsets)
        n_free += found.num_free
        n_antipodal += found.num_antipodal
        for pose, width, feat in zip(found.poses, found.widths, found.features, strict=True):
            feat["sample_index"] = float(sidx)
            poses.append(pose)
            widths.append(width)
            feats.append(feat)
    stats.update(samples=int(num), hands=int(n_hands), collision_free=int(n_free), antipodal=int(n_antipodal))
    if not poses:
        reason = REASON_NO_COLLISION_FREE if n_free == 0 else REASON_NO_ANTIPODAL
        return GraspSynthesisResult([], reason, stats)
    pose_arr = np.stack(poses)
    width_arr = np.asarray(widths)
    keep = np.ones(len(pose_arr), dtype=bool)
    for rule in approach_constraints or ():
        keep &= np.asarray(rule.allows(pose_arr, hand, width_arr), dtype=bool)
    stats["constrained"] = int(keep.sum())
    if not keep.any():
        return GraspSynthesisResult([], REASON_CONSTRAINED_OUT, stats)
    kept = np.flatnonzero(keep)
    scores = scorer.score_many([feats[i] for i in kept])
    order = kept[np.argsort(-scores, kind="stable")]
    score_of = dict(zip(kept.tolist(), scores.tolist(), strict=False))
    chosen: list[int] = []
    cos_dedup = np.cos(params.dedup_angle)
    for i in order:
        p = pose_arr[i]
        dup = False
        for j in chosen:
            q = pose_arr[j]
            if (
                np.linalg.norm(p[:3, 3] - q[:3, 3]) < params.dedup_distance
                and p[:3, 2] @ q[:3, 2] > cos_dedup
                and abs(p[:3, 1] @ q[:3, 1]) > cos_dedup
            ):
                dup = True
                break
        if not dup:
            chosen.append(int(i))
            if len(chosen) >= top_k:
                break
    out = [
        GraspCandidate(
            pose=pose_arr[i],
            width=float(width_arr[i]),
            score=float(score_of[i]),
            approach=pose_arr[i][:3, 2].copy(),
            antipodal_quality=float(feats[i]["antipodal_quality"]),
            details=feats[i],
        )
        for i in chosen
    ]
    stats["returned"] = len(out)
    return GraspSynthesisResult(out, None, stats)


def synthesize_grasps(
    object_points: np.ndarray,
    object_normals: np.ndarray | None,
    scene_points: np.ndarray | None,
    *,
    rng: np.random.Generator,
    num_samples: int = 200,
    top_k: int = 10,
    hand: HandGeometry = HSR_HAND,
    scorer: GraspScorer | None = None,
    approach_constraints: Sequence[ApproachConstraint] | None = None,
    params: SynthesisParameters = SynthesisParameters(),
) -> list[GraspCandidate]:
    """The top ``K`` grasp candidates on a target cloud, best first (``[]`` when there are none).

    Same arguments as :func:`synthesize_grasps_detailed`, which also says *why* the list is
    empty (``result.reason``): call that one where the reason matters (skills do).
    """
    return synthesize_grasps_detailed(
        object_points,
        object_normals,
        scene_points,
        rng=rng,
        num_samples=num_samples,
        top_k=top_k,
        hand=hand,
        scorer=scorer,
        approach_constraints=approach_constraints,
        params=params,
    ).candidates
