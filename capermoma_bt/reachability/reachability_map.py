"""The sampled reachability map of the HSR's arm and its inversion onto the floor.

:func:`build_reachability_map` samples the arm's joint space (arm_lift, arm_flex, arm_roll,
wrist_flex, wrist_roll uniformly within their limits; torso = 0.5 * arm_lift) and computes the
palm pose (``hand_palm_link``) and the 6x5 arm Jacobian with pinocchio on our URDF, the base
fixed at the origin. Each sample lands in a 6-D cell (:mod:`capermoma_bt.reachability.binning`);
a cell keeps its visit count, the mean and max manipulability, and its best sample (the one of
highest manipulability): its exact palm pose and joint values, a seed for IK.

Manipulability: the arm has five joints, so the 6x5 Jacobian J has rank <= 5 and Yoshikawa's
``sqrt(det(J J^T))`` is zero everywhere; we use the same measure on the arm's side,
``sqrt(det(J^T J))`` (the product of J's singular values), which vanishes exactly where the arm
loses a direction of motion.

Only non-empty cells are stored (sparse). The *inverse* map is the same cells sorted by the
part a target fixes when the base is on the floor -- (z, roll, pitch) -- with offsets into that
order (CSR), so a query is one slice; each cell gives the base's pose relative to the palm.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from tqdm import tqdm

from capermoma_bt.geometry import wrap_angle
from capermoma_bt.lazy_modules import lazy_module
from capermoma_bt.reachability.binning import MapGrid, palm_rpy
from capermoma_bt.robot.hsrb_model import kinematic_urdf_path

pin = lazy_module("pinocchio")  # imported when the arm is sampled (see capermoma_bt.lazy_modules)

#: Arm joints sampled, in order (= capermoma_bt.robot.hsrb_model.ARM_JOINTS).
SAMPLED_JOINTS = ("arm_lift_joint", "arm_flex_joint", "arm_roll_joint", "wrist_flex_joint", "wrist_roll_joint")
PALM_FRAME = "hand_palm_link"
FORMAT_VERSION = 1


@dataclass
class ReachabilityMap:
    """A sparse 6-D reachability map and its inverse index.

    Attributes:
        grid: The cell layout.
        keys: ``(C,)`` int64 linear keys of the non-empty cells, ascending.
        counts: ``(C,)`` visits per cell.
        manip_mean / manip_max: ``(C,)`` manipulability per cell.
        best_pose: ``(C, 6)`` float32 (x, y, z, roll, pitch, yaw) of each cell's best sample, base frame.
        best_q: ``(C, 5)`` float32 joint values of that sample (order :data:`SAMPLED_JOINTS`).
        inverse_order: ``(C,)`` cell indices sorted by (iz, roll, pitch).
        inverse_offsets: ``(nz * roll_bins * pitch_bins + 1,)`` CSR offsets into ``inverse_order``.
        meta: Build information (samples, seed, seconds, urdf hash, version).
    """

    grid: MapGrid
    keys: np.ndarray
    counts: np.ndarray
    manip_mean: np.ndarray
    manip_max: np.ndarray
    best_pose: np.ndarray
    best_q: np.ndarray
    inverse_order: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    inverse_offsets: np.ndarray = field(default_factory=lambda: np.zeros(1, np.int64))
    meta: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if len(self.inverse_offsets) != self.num_inverse_keys + 1:
            self.inverse_order, self.inverse_offsets = self._invert()
        self._indices = self.grid.unravel(self.keys)

    # --- shape ----------------------------------------------------------------------------
    @property
    def num_cells(self) -> int:
        return int(len(self.keys))

    @property
    def num_inverse_keys(self) -> int:
        return self.grid.shape_xyz[2] * self.grid.roll_bins * self.grid.pitch_bins

    @property
    def cell_indices(self) -> np.ndarray:
        """``(C, 6)`` (ix, iy, iz, roll, pitch, yaw) indices of the cells."""
        return self._indices

    def inverse_key(self, iz: int | np.ndarray, roll: int | np.ndarray, pitch: int | np.ndarray) -> np.ndarray:
        g = self.grid
        return (np.asarray(iz) * g.roll_bins + np.asarray(roll)) * g.pitch_bins + np.asarray(pitch)

    def _invert(self) -> tuple[np.ndarray, np.ndarray]:
        idx = self.grid.unravel(self.keys)
        inv = self.inverse_key(idx[:, 2], idx[:, 3], idx[:, 4])
        order = np.argsort(inv, kind="stable")
        offsets = np.searchsorted(inv[order], np.arange(self.num_inverse_keys + 1))
        return order.astype(np.int64), offsets.astype(np.int64)

    # --- queries --------------------------------------------------------------------------
    def lookup(self, palm_poses_base: np.ndarray) -> np.ndarray:
        """Cell index (or -1) of palm poses ``(N, 4, 4)`` given in the base frame."""
        poses = np.asarray(palm_poses_base, dtype=float).reshape(-1, 4, 4)
        ijk = self.grid.position_index(poses[:, :3, 3])
        ok = self.grid.inside(ijk)
        ang = self.grid.angle_index(palm_rpy(poses[:, :3, :3]))
        out = np.full(len(poses), -1, dtype=np.int64)
        if ok.any():
            keys = self.grid.cell_key(ijk[ok], ang[ok])
            pos = np.searchsorted(self.keys, keys)
            pos = np.minimum(pos, len(self.keys) - 1)
            hit = self.keys[pos] == keys
            out[np.flatnonzero(ok)[hit]] = pos[hit]
        return out

    def cells_for_target(self, height: float, roll: float, pitch: float) -> np.ndarray:
        """Indices of the cells whose palm height, roll and pitch bins match a target's (inverse map)."""
        g = self.grid
        iz = int(np.floor((height - g.origin[2]) / g.resolution))
        if not 0 <= iz < g.shape_xyz[2]:
            return np.zeros(0, dtype=np.int64)
        ang = g.angle_index(np.array([roll, pitch, 0.0]))
        k = int(self.inverse_key(iz, ang[0], ang[1]))
        return self.inverse_order[self.inverse_offsets[k] : self.inverse_offsets[k + 1]]

    def base_poses_for_target(self, palm_pose_world: np.ndarray, floor_z: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """Base poses (x, y, yaw) ``(K, 3)`` on the floor from which the arm reaches a palm pose.

        For every cell consistent with the target's height, roll and pitch, the base is placed
        so that the cell's best sample coincides with the target in x, y and yaw:
        ``yaw_base = yaw_target - yaw_sample``, ``xy_base = xy_target - Rz(yaw_base) xy_sample``.

        Returns:
            (base poses ``(K, 3)``, cell indices ``(K,)``).
        """
        t = np.asarray(palm_pose_world, dtype=float)
        rpy = palm_rpy(t[None, :3, :3])[0]
        cells = self.cells_for_target(float(t[2, 3] - floor_z), float(rpy[0]), float(rpy[1]))
        if len(cells) == 0:
            return np.zeros((0, 3)), cells
        sample = self.best_pose[cells].astype(float)
        yaw = rpy[2] - sample[:, 5]
        c, s = np.cos(yaw), np.sin(yaw)
        bx = t[0, 3] - (c * sample[:, 0] - s * sample[:, 1])
        by = t[1, 3] - (s * sample[:, 0] + c * sample[:, 1])
        yaw = wrap_angle(yaw)
        return np.column_stack([bx, by, yaw]), cells

    # --- persistence ----------------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        """Write the map (forward cells and inverse index) to a compressed ``.npz``."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        g = self.grid
        np.savez_compressed(
            path,
            version=np.int64(FORMAT_VERSION),
            origin=np.asarray(g.origin),
            shape_xyz=np.asarray(g.shape_xyz),
            resolution=np.float64(g.resolution),
            angle_bins=np.asarray([g.roll_bins, g.pitch_bins, g.yaw_bins]),
            keys=self.keys,
            counts=self.counts,
            manip_mean=self.manip_mean,
            manip_max=self.manip_max,
            best_pose=self.best_pose,
            best_q=self.best_q,
            inverse_order=self.inverse_order.astype(np.int32),
            inverse_offsets=self.inverse_offsets.astype(np.int64),
            meta_keys=np.asarray(list(self.meta.keys()), dtype=str),
            meta_values=np.asarray([str(v) for v in self.meta.values()], dtype=str),
        )
        return path

    @classmethod
    def load(cls, path: str | Path) -> ReachabilityMap:
        """Read a map written by :meth:`save`.

        Raises:
            ValueError: The file is not a reachability map of this format version.
        """
        with np.load(Path(path), allow_pickle=False) as data:
            if "version" not in data or int(data["version"]) != FORMAT_VERSION:
                raise ValueError(f"{path}: not a capermoma reachability map (format {FORMAT_VERSION})")
            bins = data["angle_bins"]
            ox, oy, oz = (float(v) for v in data["origin"])
            nx, ny, nz = (int(v) for v in data["shape_xyz"])
            grid = MapGrid(
                (ox, oy, oz),
                (nx, ny, nz),
                float(data["resolution"]),
                int(bins[0]),
                int(bins[1]),
                int(bins[2]),
            )
            meta = dict(zip(data["meta_keys"].tolist(), data["meta_values"].tolist(), strict=False))
            return cls(
                grid,
                data["keys"],
                data["counts"],
                data["manip_mean"],
                data["manip_max"],
                data["best_pose"],
                data["best_q"],
                data["inverse_order"].astype(np.int64),
                data["inverse_offsets"],
                meta,
            )


def _arm_model():
    model = pin.buildModelFromUrdf(str(kinematic_urdf_path()))
    return pin, model


def sample_arm(
    num_samples: int, rng: np.random.Generator, *, chunk: int = 50_000, progress: Callable[[int], None] | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Random arm configurations and their palm poses and manipulability, with pinocchio.

    Returns:
        (q ``(N, 5)``, palm poses ``(N, 4, 4)`` in the base frame, manipulability ``(N,)``).
    """
    pin, model = _arm_model()
    data = model.createData()
    frame = model.getFrameId(PALM_FRAME)
    arm_ids = [model.getJointId(n) for n in SAMPLED_JOINTS]
    q_idx = np.array([model.idx_qs[j] for j in arm_ids])
    v_idx = np.array([model.idx_vs[j] for j in arm_ids])
    torso_q = model.idx_qs[model.getJointId("torso_lift_joint")]
    lower = model.lowerPositionLimit[q_idx]
    upper = model.upperPositionLimit[q_idx]
    q_arm = rng.uniform(lower, upper, size=(num_samples, len(q_idx)))
    poses = np.empty((num_samples, 4, 4))
    jac = np.empty((num_samples, 6, len(q_idx)))
    q_full = pin.neutral(model)
    frame_jacobian = pin.computeFrameJacobian
    world_aligned = pin.LOCAL_WORLD_ALIGNED
    placements = data.oMf
    for start in range(0, num_samples, chunk):
        stop = min(start + chunk, num_samples)
        for i in range(start, stop):
            q_full[q_idx] = q_arm[i]
            q_full[torso_q] = 0.5 * q_arm[i, 0]
            # computeFrameJacobian runs the forward kinematics and updates the frame's placement
            jac[i] = frame_jacobian(model, data, q_full, frame, world_aligned)[:, v_idx]
            poses[i] = placements[frame].homogeneous
        if progress is not None:
            progress(stop - start)
    jtj = np.einsum("nki,nkj->nij", jac, jac)
    manip = np.sqrt(np.clip(np.linalg.det(jtj), 0.0, None))
    return q_arm, poses, manip


def build_reachability_map(
    num_samples: int = 1_500_000,
    *,
    rng: np.random.Generator | None = None,
    resolution: float = 0.05,
    show_progress: bool = False,
) -> ReachabilityMap:
    """Sample the arm and fill the map (see the module's docstring).

    Args:
        num_samples: Joint-space samples.
        rng: Generator for the samples (default: seeded with 0, so a build is reproducible).
        resolution: Position cell size (m).
        show_progress: Draw a tqdm progress bar on stderr.
    """
    rng = rng if rng is not None else np.random.default_rng(0)
    t0 = time.perf_counter()
    bar = None
    if show_progress:
        bar = tqdm(total=num_samples, unit="sample", desc="reachability", unit_scale=True)
    try:
        q, poses, manip = sample_arm(num_samples, rng, progress=bar.update if bar else None)
    finally:
        if bar is not None:
            bar.close()
    xyz = poses[:, :3, 3]
    rpy = palm_rpy(poses[:, :3, :3])
    lo = np.floor(xyz.min(axis=0) / resolution) * resolution
    hi = np.ceil(xyz.max(axis=0) / resolution) * resolution
    nx, ny, nz = (int(v) for v in np.maximum(np.rint((hi - lo) / resolution).astype(int), 1))
    shape = (nx, ny, nz)
    ox, oy, oz = (float(v) for v in lo)
    grid = MapGrid((ox, oy, oz), shape, resolution)
    ijk = np.clip(grid.position_index(xyz), 0, np.asarray(shape) - 1)
    keys = grid.cell_key(ijk, grid.angle_index(rpy))
    # group by key; within a key, the last entry after sorting by manipulability is the best sample
    order = np.lexsort((manip, keys))
    sk = keys[order]
    boundaries = np.flatnonzero(np.diff(sk)) + 1
    starts = np.concatenate([[0], boundaries])
    ends = np.concatenate([boundaries, [len(sk)]])
    counts = (ends - starts).astype(np.int32)
    m_sorted = manip[order]
    manip_sum = np.add.reduceat(m_sorted, starts)
    best = order[ends - 1]
    cell_map = ReachabilityMap(
        grid=grid,
        keys=sk[starts].astype(np.int64),
        counts=counts,
        manip_mean=(manip_sum / counts).astype(np.float32),
        manip_max=m_sorted[ends - 1].astype(np.float32),
        best_pose=np.column_stack([xyz[best], rpy[best]]).astype(np.float32),
        best_q=q[best].astype(np.float32),
        meta={
            "samples": num_samples,
            "resolution": resolution,
            "seconds": round(time.perf_counter() - t0, 2),
            "joints": ",".join(SAMPLED_JOINTS),
            "frame": PALM_FRAME,
        },
    )
    return cell_map
