"""What the robot knows of a room it has never seen: the map, the target, the target's surface.

:class:`WorldModel` gathers the per-frame perception that several skills share, so that it runs
once per sensor reading whichever skills are ticking: the 2-D occupancy grid (laser and depth),
detection on every frame, the target tracker (which keeps decoys and false positives from being
taken for the target), and, once mapping is switched on, the target's TSDF and the scene volume.
It holds no robot: the caller hands it each frame and scan, so it is tested on synthetic data.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from capermoma_bt.mapping.occupancy import OccupancyGrid
from capermoma_bt.mapping.tsdf import TargetMapper
from capermoma_bt.perception.detection import Detection, Detector
from capermoma_bt.perception.projection import depth_to_points
from capermoma_bt.perception.tracking import TargetTracker, TrackUpdate
from capermoma_bt.robot import hsrb_model
from capermoma_bt.robot.interface import CameraFrame, LaserScan, Pose2D


@dataclass
class PerceptionStats:
    frames: int = 0
    detector_errors: int = 0
    last_detector_error: str | None = None
    mapped_frames: int = 0
    target_seen_frames: int = 0
    history: list[tuple[float, bool]] = field(default_factory=list)  # (stamp, target seen)


class WorldModel:
    """The shared, incrementally built model of the scene.

    Args:
        target_label: the label of the object to find.
        detector: a :class:`~capermoma_bt.perception.detection.Detector` (oracle, colour, ...).
        grid: the occupancy grid (default: 5 cm cells, growing as the robot explores).
        tracker: the target tracker (default: gating as documented in perception.tracking).
        mapper: the target TSDF (default: 5 mm target voxels, 2 cm scene voxels).
        self_filter: optional ``(frame) -> bool mask`` of pixels that show the robot itself; they
            are dropped before mapping (a real robot renders its model for this).
        depth_stride: pixel stride of the depth image for the occupancy update.
        robot_radius, inflation: the planning grid's inflation (hard radius, then the soft margin).
        search_range: metres within which a camera image counts as having searched a surface
            (beyond it the target would be too small to detect).
    """

    def __init__(
        self,
        target_label: str,
        detector: Detector,
        *,
        grid: OccupancyGrid | None = None,
        tracker: TargetTracker | None = None,
        mapper: TargetMapper | None = None,
        self_filter: Callable[[CameraFrame], np.ndarray] | None = None,
        depth_stride: int = 2,
        robot_radius: float = hsrb_model.NAV_ROBOT_RADIUS,
        inflation: float = hsrb_model.NAV_INFLATION,
        search_range: float = 2.5,
    ) -> None:
        self.target_label = target_label
        self.detector = detector
        self.grid = grid or OccupancyGrid()
        # objects on one table stand ~10 cm apart: a tight gate keeps neighbours apart
        # It locks by itself after three confirmations (Explore's default), whichever skill is
        # ticking: under a UtilitySelector the approach may already be under way by then.
        self.tracker = tracker or TargetTracker(
            target_label, min_score=0.3, gate_m=0.08, gate_per_m=0.03, lock_after=3, lock_min_score=0.3
        )
        self.mapper = mapper or TargetMapper()
        self.self_filter = self_filter
        self.depth_stride = depth_stride
        self.robot_radius, self.inflation = robot_radius, inflation
        self.mapping = False
        self.stats = PerceptionStats()
        self.stamp: float | None = None
        self.frame: CameraFrame | None = None
        self.detections: list[Detection] = []
        self.track: TrackUpdate | None = None
        self._blocked_cache: dict | None = None
        self.held_object = False
        self._last_known: np.ndarray | None = None
        #: whether MapObject has published a map of the target (cleared when it starts a new one)
        self.map_published = False
        #: where approaches to the target ended (a re-map may ask for another view)
        self.approach_poses: list[np.ndarray] = []
        self.search_range = search_range
        self._seen = np.zeros(self.grid.shape, bool)
        self._seen_origin = self.grid.origin.copy()

    # ------------------------------------------------------------------------------- updates
    def update(self, frame: CameraFrame, scan: LaserScan | None, base_pose: Pose2D) -> bool:
        """Fold one reading in; returns False when this stamp was already seen (nothing done)."""
        if self.stamp is not None and frame.stamp <= self.stamp:
            return False
        self.stamp = frame.stamp
        self.frame = frame
        self.stats.frames += 1
        if self.self_filter is not None:
            own = self.self_filter(frame)
            if own is not None and own.any():
                depth = frame.depth.copy()
                depth[own] = np.nan
                frame = _with_depth(frame, depth)
                self.frame = frame
        if scan is not None:
            self.grid.update_scan(scan)
        self.grid.update_depth(frame, stride=self.depth_stride)
        self._mark_seen(frame)
        # the robot's own footprint is free, whatever the sensors made of it
        self.grid.clear_disk(base_pose.x, base_pose.y, hsrb_model.BASE_RADIUS)
        try:
            self.detections = list(self.detector.detect(frame))
        except Exception as exc:  # noqa: BLE001 - a detector plugin that raises costs one frame
            self.detections = []
            self.stats.detector_errors += 1
            self.stats.last_detector_error = f"{type(exc).__name__}: {exc}"
        self.track = self.tracker.update(frame, self.detections)
        detection = self.track.detection
        seen = detection is not None
        self.stats.target_seen_frames += int(seen)
        self.stats.history.append((frame.stamp, seen))
        if self.mapping and self.tracker.locked and detection is not None and not self.held_object:
            report = self.mapper.integrate(frame, detection.mask)
            self.stats.mapped_frames += int(getattr(report, "target_pixels", 1) > 0)
        return True

    def _align_seen(self) -> np.ndarray:
        """The camera-coverage layer, re-embedded when the occupancy grid has grown."""
        grid = self.grid
        if self._seen.shape != grid.shape or not np.allclose(self._seen_origin, grid.origin):
            new = np.zeros(grid.shape, bool)
            dc, dr = np.round((self._seen_origin - grid.origin) / grid.resolution).astype(int)
            h, w = self._seen.shape
            new[dr : dr + h, dc : dc + w] = self._seen
            self._seen, self._seen_origin = new, grid.origin.copy()
        return self._seen

    def _mark_seen(self, frame: CameraFrame) -> None:
        seen = self._align_seen()
        pts = depth_to_points(frame, stride=4)
        if len(pts) == 0:
            return
        cam = frame.T_map_camera[:3, 3]
        pts = pts[np.linalg.norm(pts - cam, axis=1) <= self.search_range]
        rc = self.grid.world_to_cell(pts[:, :2])
        h, w = seen.shape
        ok = (rc[:, 0] >= 0) & (rc[:, 0] < h) & (rc[:, 1] >= 0) & (rc[:, 1] < w)
        seen[rc[ok, 0], rc[ok, 1]] = True

    def search_unseen(self) -> np.ndarray:
        """Cells still worth a look for the target: never observed, or an obstacle (a table top, a
        shelf) that no camera image has covered within ``search_range``."""
        seen = self._align_seen()
        return self.grid.unknown() | (self.grid.occupied() & ~seen)

    def reacquire(self, radius: float = 0.6, confirmations: int = 3) -> None:
        """Forget the target's lock (it may have rolled away) and take it again near where it was.

        The tracker starts afresh, but only detections within ``radius`` (metres, on the floor plane)
        of the last estimate count, and it locks by itself after ``confirmations`` frames: the
        target is found again where it can have gone, and a decoy elsewhere cannot take its place.
        """
        last = self.target_estimate
        self._last_known = None if last is None else np.asarray(last, float).copy()
        self.tracker.reset()
        self.tracker.lock_after = confirmations
        if last is not None:
            centre = np.asarray(last, float)[:2].copy()
            self.tracker.region = lambda p, c=centre, r=radius: bool(np.hypot(*(np.asarray(p)[:2] - c)) <= r)

    def confidence(self, confirmations: int = 3) -> float:
        """How sure the model is that it has found the target: 1 once locked, else the best
        hypothesis' streak of confirmations over ``confirmations`` (0 with no hypothesis)."""
        if self.tracker.locked:
            return 1.0
        best = self.tracker.best()
        if best is None:
            return 0.0
        return min(1.0, len(best.streak) / max(1, confirmations))

    # ------------------------------------------------------------------------------- queries
    @property
    def target_estimate(self) -> np.ndarray | None:
        """The tracked target position (map frame); while a re-acquisition has not found it yet,
        where it was last known; None before any detection."""
        estimate = self.tracker.estimate
        if estimate is not None:
            self._last_known = estimate
            return estimate
        return None if self._last_known is None else self._last_known.copy()

    @property
    def target_in_view(self) -> bool:
        return self.track is not None and self.track.detection is not None

    def blocked(self, hard: bool = False) -> np.ndarray:
        """The planning grid: obstacles inflated by robot radius + inflation, or, with ``hard``, by
        the robot radius and a 2 cm margin only (the inscribed radius: narrow doorways), cached until
        the grid changes."""
        key = (self.grid.version, hard)
        cache = self._blocked_cache if self._blocked_cache is not None else {}
        if key not in cache:
            margin = 0.02 if hard else self.inflation
            cache = {k: v for k, v in cache.items() if k[0] == key[0]}
            cache[key] = self.grid.plan_blocked(self.robot_radius, margin, False)
            self._blocked_cache = cache
        return cache[key]

    @property
    def resolution(self) -> float:
        return self.grid.resolution

    @property
    def origin(self) -> np.ndarray:
        return self.grid.origin

    def table_extent(self, xy: Sequence[float], directions: np.ndarray, max_range: float = 2.0) -> np.ndarray:
        """Distance from ``xy`` to the edge of the furniture under it along each unit direction.

        Walks outward on the occupancy grid from the target until it leaves occupied cells (the
        table under the object) and returns the first distance that is no longer occupied; 0 where
        the target's cell is not occupied at all.
        """
        occupied = self.grid.occupied()
        res = self.grid.resolution
        steps = np.arange(0.0, max_range, res * 0.5)
        out = np.zeros(len(directions))
        h, w = occupied.shape
        for i, d in enumerate(np.asarray(directions, float)):
            pts = np.asarray(xy, float)[None, :2] + steps[:, None] * d[None, :2]
            rc = self.grid.world_to_cell(pts)
            inside = (rc[:, 0] >= 0) & (rc[:, 0] < h) & (rc[:, 1] >= 0) & (rc[:, 1] < w)
            occ = np.zeros(len(pts), bool)
            occ[inside] = occupied[rc[inside, 0], rc[inside, 1]]
            # the first free sample after the last occupied run that started near the target
            if not occ[: max(1, int(0.15 / (res * 0.5)))].any():
                out[i] = 0.0
                continue
            first_free = int(np.argmax(~occ)) if (~occ).any() else len(occ) - 1
            out[i] = steps[first_free]
        return out


def _with_depth(frame: CameraFrame, depth: np.ndarray) -> CameraFrame:
    return replace(frame, depth=depth)
