"""Scan matching: the base's pose from its laser scan and its own laser occupancy map.

:class:`ScanLocaliser` keeps the robot's own map (a laser-only :class:`~capermoma_bt.mapping.OccupancyGrid`,
built from scans placed at the *estimated* pose, as on a real robot) and a correction ``map <- odom``
in SE(2). Each scan taken after the odometry moved is matched to the map's occupied cells with
open3d's point-to-point ICP (the scan's points at z = 0, the odometry estimate as the initial guess);
a match that passes the gates of :class:`MatchSettings` (enough points, fitness, inlier RMSE, a
plausible size of the correction, a planar result) moves the correction, one that fails leaves the
odometry alone. Every ``key_motion`` of motion the scan is added to the map at the
corrected pose (after a good match; after ``blind_distance`` without one the scan is added anyway,
so that a new room still gets mapped).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from capermoma_bt.lazy_modules import lazy_module
from capermoma_bt.localisation.odometry import compose, inverse, relative
from capermoma_bt.mapping.occupancy import OccupancyGrid
from capermoma_bt.robot.interface import LaserScan, Pose2D

o3d = lazy_module("open3d")


@dataclass(frozen=True)
class MotionGate:
    """A motion threshold: a translation (m) and a rotation (rad) that a pose change is measured against.

    Attributes:
        xy: the translation (m), compared with the change's planar distance.
        theta: the rotation (rad), compared with the change's turn.
    """

    xy: float
    theta: float

    def reached_by(self, delta: np.ndarray) -> bool:
        """Whether the pose change ``delta = (dx, dy, dtheta)`` moved or turned at least this much."""
        return math.hypot(delta[0], delta[1]) >= self.xy or abs(delta[2]) >= self.theta

    def exceeded_by(self, delta: np.ndarray) -> bool:
        """Whether ``delta`` moved or turned more than this."""
        return math.hypot(delta[0], delta[1]) > self.xy or abs(delta[2]) > self.theta


@dataclass(frozen=True)
class MatchSettings:
    """ICP and its gates; lengths in m, angles in rad.

    Attributes:
        max_correspondence: ICP's first pass pairs points closer than this.
        fine_correspondence: a second pass, from the first's result, with this tighter distance.
        max_iterations: ICP iterations per pass.
        min_points: fewest scan points (and map points) to try a match.
        min_fitness: fewest scan points, as a fraction, with a map point within ``fine_correspondence``.
        max_rmse: largest inlier RMSE of the accepted match.
        max_correction: largest accepted move away from the odometry guess.
        min_motion: match only once the odometry moved this much since the last match.
        key_motion: add the scan to the map once the estimate moved this much since the last one.
        blind_distance: add the scan even without a good match after this much motion without one.
        resolution: cell size of the robot's own map.
    """

    max_correspondence: float = 0.10
    fine_correspondence: float = 0.04
    max_iterations: int = 30
    min_points: int = 60
    min_fitness: float = 0.4
    max_rmse: float = 0.025
    max_correction: MotionGate = MotionGate(0.15, 0.10)
    min_motion: MotionGate = MotionGate(0.005, math.radians(0.3))
    key_motion: MotionGate = MotionGate(0.10, math.radians(5.0))
    blind_distance: float = 0.5
    resolution: float = 0.025


@dataclass(frozen=True)
class MatchResult:
    """One scan match: the matched base pose ``(x, y, theta)``, ICP's scores and whether the gates passed."""

    pose: np.ndarray
    fitness: float
    rmse: float
    accepted: bool
    reason: str = ""


def scan_points(ranges: np.ndarray, angles: np.ndarray, range_max: float, laser_in_base: np.ndarray) -> np.ndarray:
    """The scan's hit points ``(N, 2)`` in the base frame (rays without a return dropped)."""
    ranges = np.asarray(ranges, float)
    ok = np.isfinite(ranges) & (ranges > 0.0) & (ranges < range_max)
    r, a = ranges[ok], np.asarray(angles, float)[ok] + laser_in_base[2]
    return np.stack([laser_in_base[0] + r * np.cos(a), laser_in_base[1] + r * np.sin(a)], axis=1)


def _cloud(points: np.ndarray):
    xyz = np.zeros((len(points), 3))
    xyz[:, :2] = points
    return o3d.geometry.PointCloud(o3d.utility.Vector3dVector(xyz))


def _matrix(pose: np.ndarray) -> np.ndarray:
    c, s = math.cos(pose[2]), math.sin(pose[2])
    m = np.eye(4)
    m[:2, :2] = [[c, -s], [s, c]]
    m[:2, 3] = pose[:2]
    return m


def match_scan(
    points: np.ndarray, guess: np.ndarray, target: np.ndarray, settings: MatchSettings | None = None
) -> MatchResult:
    """Match scan points (base frame, ``(N, 2)``) to map points (``(M, 2)``) from the base pose ``guess``.

    Returns:
        the matched pose and ICP's fitness / inlier RMSE of the fine pass; ``accepted`` False (with
        the reason) when a gate fails, and then ``pose`` is the guess.
    """
    cfg = settings if settings is not None else MatchSettings()
    guess = np.asarray(guess, float)
    if len(points) < cfg.min_points or len(target) < cfg.min_points:
        return MatchResult(guess, 0.0, math.inf, False, f"too few points (scan {len(points)}, map {len(target)})")
    reg = o3d.pipelines.registration
    source, cloud = _cloud(points), _cloud(target)
    criteria = reg.ICPConvergenceCriteria(max_iteration=cfg.max_iterations)
    estimation = reg.TransformationEstimationPointToPoint()
    coarse = reg.registration_icp(source, cloud, cfg.max_correspondence, _matrix(guess), estimation, criteria)
    fine = reg.registration_icp(source, cloud, cfg.fine_correspondence, coarse.transformation, estimation, criteria)
    T = np.asarray(fine.transformation)
    pose = np.array([T[0, 3], T[1, 3], math.atan2(T[1, 0], T[0, 0])])
    fitness, rmse = float(fine.fitness), float(fine.inlier_rmse)
    move = relative(guess, pose)
    if abs(T[2, 2] - 1.0) > 1e-6 or abs(T[2, 3]) > 1e-6:
        reason = "not planar"
    elif fitness < cfg.min_fitness:
        reason = f"fitness {fitness:.2f} < {cfg.min_fitness}"
    elif rmse > cfg.max_rmse:
        reason = f"inlier RMSE {rmse:.3f} > {cfg.max_rmse}"
    elif cfg.max_correction.exceeded_by(move):
        reason = f"correction ({move[0]:.3f}, {move[1]:.3f}, {move[2]:.3f}) too large"
    else:
        return MatchResult(pose, fitness, rmse, True)
    return MatchResult(guess, fitness, rmse, False, reason)


class ScanLocaliser:
    """The robot's own laser map and the ``map <- odom`` correction (see the module doc).

    Args:
        start: the start pose ``(x, y, theta)``, where map and odometry agree.
        settings: ICP, gates and map update.
    """

    def __init__(self, start: np.ndarray, settings: MatchSettings | None = None) -> None:
        self.settings = settings if settings is not None else MatchSettings()
        x, y = float(start[0]), float(start[1])
        self.grid = OccupancyGrid(resolution=self.settings.resolution, bounds=(x - 8.0, y - 8.0, x + 8.0, y + 8.0))
        self.correction = np.zeros(3)  # map <- odom
        self._last_match: np.ndarray | None = None  # odometry pose of the last match
        self._last_key: np.ndarray | None = None  # estimate at the last map update
        self._blind = 0.0  # odometry distance since the last good match
        self._target = np.zeros((0, 2))
        self._target_version = -1
        # the mean of the hits that fell in each cell, keyed by the cell's index from the first origin
        # (the grid grows by whole cells): the ICP target, instead of the cells' centres
        self._anchor = self.grid.origin.copy()
        self._hit_keys = np.zeros(0, np.int64)
        self._hit_sums = np.zeros((0, 3))  # sum x, sum y, count
        #: counts of matches: accepted, rejected
        self.accepted = 0
        self.rejected = 0
        self.last: MatchResult | None = None

    def estimate(self, odom: np.ndarray) -> np.ndarray:
        """The base pose in the map from an odometry pose: correction * odometry."""
        return compose(self.correction, np.asarray(odom, float))

    def _keys(self, rc: np.ndarray) -> np.ndarray:
        """Cells ``(N, 2)`` (row, col) of the grid now as keys that survive the grid's growth."""
        off = np.round((self.grid.origin - self._anchor) / self.grid.resolution).astype(np.int64)
        return (rc[:, 0] + off[1]) * (1 << 32) + (rc[:, 1] + off[0])

    def map_points(self) -> np.ndarray:
        """One point ``(M, 2)`` per occupied cell of the map, the ICP target: the mean of the laser hits
        that fell in it (the cell's centre where none did).

        The centres would quantise the map to a cell (2.5 cm): the scan's points sit anywhere in their
        cells, and ICP settles on an offset of up to half a cell that stays for the whole trial.
        """
        if self._target_version != self.grid.version:
            cells = np.argwhere(self.grid.occupied())
            points = self.grid.cell_to_world(cells) if len(cells) else np.zeros((0, 2))
            if len(cells) and len(self._hit_keys):
                keys = self._keys(cells)
                at = np.clip(np.searchsorted(self._hit_keys, keys), 0, len(self._hit_keys) - 1)
                found = self._hit_keys[at] == keys
                sums = self._hit_sums[at[found]]
                points[found] = sums[:, :2] / sums[:, 2:3]
            self._target = points
            self._target_version = self.grid.version
        return self._target

    def _add_hits(self, hits: np.ndarray) -> None:
        """Add laser hits (map frame, ``(N, 2)``) to the per-cell sums."""
        keys = self._keys(self.grid.world_to_cell(hits))
        all_keys = np.concatenate([self._hit_keys, keys])
        all_sums = np.vstack([self._hit_sums, np.column_stack([hits, np.ones(len(hits))])])
        self._hit_keys, inverse_idx = np.unique(all_keys, return_inverse=True)
        sums = np.zeros((len(self._hit_keys), 3))
        np.add.at(sums, inverse_idx.ravel(), all_sums)
        self._hit_sums = sums

    def update(self, odom: np.ndarray, scan: LaserScan, laser_in_base: np.ndarray) -> MatchResult | None:
        """Take one scan (``scan``'s own pose is ignored) at odometry pose ``odom``; the match, if one was tried.

        Args:
            odom: the odometry pose when the scan was taken.
            scan: the laser scan (ranges and angles in the laser frame).
            laser_in_base: the laser's pose ``(x, y, theta)`` in the base frame.
        """
        odom = np.asarray(odom, float)
        cfg = self.settings
        result = None
        if self._last_match is None:
            self._last_match = odom
        else:
            motion = relative(self._last_match, odom)
            if cfg.min_motion.reached_by(motion):
                self._blind += math.hypot(motion[0], motion[1])
                self._last_match = odom
                points = scan_points(scan.ranges, scan.angles(), scan.range_max, laser_in_base)
                result = match_scan(points, self.estimate(odom), self.map_points(), cfg)
                self.last = result
                if result.accepted:
                    self.correction = compose(result.pose, inverse(odom))
                    self.accepted += 1
                    self._blind = 0.0
                else:
                    self.rejected += 1
        estimate = self.estimate(odom)
        key = self._last_key is None
        if not key:
            moved = relative(self._last_key, estimate)  # type: ignore[arg-type]
            far = cfg.key_motion.reached_by(moved)
            key = far and ((result is not None and result.accepted) or self._blind >= cfg.blind_distance)
        if key:
            self._add_to_map(scan, estimate, laser_in_base)
        return result

    def _add_to_map(self, scan: LaserScan, base: np.ndarray, laser_in_base: np.ndarray) -> None:
        T = Pose2D(*compose(base, laser_in_base)).matrix()
        self.grid.update_scan(
            LaserScan(scan.stamp, scan.angle_min, scan.angle_increment, scan.ranges, scan.range_max, T)
        )
        hits = scan_points(scan.ranges, scan.angles(), scan.range_max, np.zeros(3))  # laser frame
        if len(hits):
            self._add_hits(hits @ T[:2, :2].T + T[:2, 3])
        self._last_key = base
        self._blind = 0.0
