"""Keeping one target hypothesis in the map frame across frames.

Detections alone are not trusted: a detector misses, reports false positives, and a scene may hold
a decoy of the same label (scenario 4). :class:`TargetTracker` keeps a few *hypotheses* (3-D
positions in the map frame, from :func:`~capermoma_bt.perception.projection.detection_point`)
and decides which one is the target.

Rules (per :meth:`TargetTracker.update`):

1. Candidates are the frame's detections of the target label with ``score >= min_score``, a
   usable depth, and (when a ``region`` predicate is given) a point inside the region.
2. Gating: a candidate belongs to a hypothesis when it lies within
   ``gate_m + gate_per_m * range`` of it (range: camera to point; depth noise grows with range).
   Pairs are assigned greedily, nearest first, one candidate per hypothesis. A second candidate
   within the gate of a hypothesis matched or started in the same frame is a duplicate (a split
   mask) and ignored; any other unassigned candidate starts a new hypothesis (best score first).
3. Streaks: each hypothesis keeps the scores of its consecutive confirmations. A frame in which a
   hypothesis *should* have been seen (it projects into the image, in range, not hidden behind
   nearer depth) but was not clears its streak; a hypothesis out of view keeps its streak, so
   turning the head away is not a miss. Hypotheses missed ``max_misses`` times in a row are
   dropped.
4. Before lock, the target is the hypothesis with the longest current streak; ties go to the one
   with more confirmations in total, then to the higher mean score. A false positive that jumps
   between places never builds a streak; a real object seen frame after frame does.
5. Lock: when the best hypothesis' last ``lock_after`` confirmations all have
   ``score >= lock_min_score`` (or when :meth:`lock` is called), the tracker locks onto it. Once
   locked, only candidates within the gate of the locked estimate are accepted; every other
   candidate, however high its score (a decoy on another table), is rejected, and no new
   hypotheses are made. This is what keeps the mapping on the right instance.

Positions are running means for the first ``1/smoothing`` confirmations, then an exponential
average with weight ``smoothing``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import cast

import numpy as np

from capermoma_bt.perception.detection import Detection
from capermoma_bt.perception.projection import detection_point, in_image, project
from capermoma_bt.robot.interface import CameraFrame


@dataclass
class Hypothesis:
    """One candidate position of the target."""

    ident: int
    position: np.ndarray
    streak: list[float] = field(default_factory=list)
    total_hits: int = 0
    score_sum: float = 0.0
    misses: int = 0
    last_seen: float = float("nan")

    @property
    def mean_score(self) -> float:
        return self.score_sum / self.total_hits if self.total_hits else 0.0

    def rank(self) -> tuple[int, int, float]:
        return (len(self.streak), self.total_hits, self.mean_score)


@dataclass(frozen=True)
class TrackUpdate:
    """What one :meth:`TargetTracker.update` decided.

    Attributes:
        detection: The frame's detection assigned to the target, or ``None``.
        point: Its 3-D point (map frame), or ``None``.
        rejected: Target-label detections not taken as the target this frame.
        expected_visible: Whether the target estimate should have been visible in this frame.
    """

    detection: Detection | None
    point: np.ndarray | None
    rejected: tuple[Detection, ...]
    expected_visible: bool


class TargetTracker:
    """Target hypothesis tracking with gating, streak confirmation and lock (see module doc).

    Args:
        label: The target's label.
        gate_m: Gate radius at zero range (m).
        gate_per_m: Gate growth per metre of range.
        min_score: Detections below this score are ignored.
        lock_after: Lock automatically after this many consecutive confirmations (``None``: only
            by :meth:`lock`).
        lock_min_score: Score each of those confirmations needs.
        smoothing: Weight of a new point in the exponential average of the position.
        max_hypotheses: At most this many hypotheses are kept (the weakest is dropped).
        max_misses: A hypothesis missed this many times in a row while it should have been seen
            is dropped (never the locked one).
        region: Optional predicate on map-frame points; candidates outside it are ignored.
        visibility_margin_px: A point this close to the image's border does not count as visible.
        occlusion_tol_m: A point is hidden when the depth image is this much nearer than it.
        locked_gate_scale: Once locked, the gate shrinks by this factor: the target's position is
            known well by then, and a neighbour on the same table (a false positive on it) must not
            pull the estimate, or the map, toward itself.
    """

    def __init__(
        self,
        label: str,
        gate_m: float = 0.15,
        gate_per_m: float = 0.05,
        min_score: float = 0.0,
        lock_after: int | None = None,
        lock_min_score: float = 0.5,
        smoothing: float = 0.3,
        max_hypotheses: int = 8,
        max_misses: int = 3,
        region: Callable[[np.ndarray], bool] | None = None,
        visibility_margin_px: float = 4.0,
        occlusion_tol_m: float = 0.10,
        locked_gate_scale: float = 0.5,
    ) -> None:
        self.label = label
        self.gate_m, self.gate_per_m = gate_m, gate_per_m
        self.min_score = min_score
        self.lock_after, self.lock_min_score = lock_after, lock_min_score
        self.smoothing = smoothing
        self.max_hypotheses, self.max_misses = max_hypotheses, max_misses
        self.region = region
        self.locked_gate_scale = locked_gate_scale
        self.visibility_margin_px, self.occlusion_tol_m = visibility_margin_px, occlusion_tol_m
        self.hypotheses: list[Hypothesis] = []
        self.locked_id: int | None = None
        self.last_update: TrackUpdate | None = None
        self._next_id = 0

    # ---- queries ----------------------------------------------------------------------
    @property
    def locked(self) -> bool:
        return self.locked_id is not None

    def best(self) -> Hypothesis | None:
        """The locked hypothesis, or before lock the best ranked one (rule 4)."""
        if self.locked_id is not None:
            return next(h for h in self.hypotheses if h.ident == self.locked_id)
        if not self.hypotheses:
            return None
        return max(self.hypotheses, key=lambda h: (h.rank(), -h.ident))

    @property
    def estimate(self) -> np.ndarray | None:
        """The target's position in the map frame, or ``None`` before any detection."""
        h = self.best()
        return None if h is None else h.position.copy()

    def confirmed(self, k: int, min_score: float) -> bool:
        """Whether the target's last ``k`` consecutive confirmations all scored ``>= min_score``."""
        h = self.best()
        return h is not None and len(h.streak) >= k and min(h.streak[-k:]) >= min_score

    def lock(self) -> bool:
        """Lock onto the current best hypothesis; ``False`` when there is none."""
        h = self.best()
        if h is None:
            return False
        self.locked_id = h.ident
        self.hypotheses = [h]
        return True

    def reset(self) -> None:
        self.hypotheses, self.locked_id, self.last_update = [], None, None

    def gate(self, point: np.ndarray, camera_position: np.ndarray) -> float:
        gate = self.gate_m + self.gate_per_m * float(np.linalg.norm(point - camera_position))
        return gate * self.locked_gate_scale if self.locked else gate

    def expected_visible(self, position: np.ndarray, frame: CameraFrame) -> bool:
        """Whether a point should appear in ``frame``: in view, in range and not occluded."""
        # one (3,) point: project returns floats
        u, v, z = cast("tuple[float, float, float]", project(position, frame))
        intr = frame.intrinsics
        if not (intr.near <= z <= intr.far) or not in_image(u, v, frame, self.visibility_margin_px):
            return False
        d = frame.depth[int(round(v)), int(round(u))]
        # Unknown depth: we cannot tell, so do not count a miss.
        return bool(np.isfinite(d) and d >= z - self.occlusion_tol_m)

    # ---- update -----------------------------------------------------------------------
    def update(self, frame: CameraFrame, detections: Sequence[Detection]) -> TrackUpdate:
        """Associate one frame's detections with the hypotheses (rules 1-5)."""
        cam = frame.T_map_camera[:3, 3]
        cands: list[tuple[Detection, np.ndarray]] = []
        rejected: list[Detection] = []
        for det in detections:
            if det.label != self.label:
                continue
            p = detection_point(det, frame) if det.score >= self.min_score else None
            if p is None or (self.region is not None and not self.region(p)):
                rejected.append(det)
                continue
            cands.append((det, p))

        # Greedy nearest-first assignment within the gate (rule 2), keyed by hypothesis ident.
        assigned: dict[int, tuple[Detection, np.ndarray]] = {}
        used: set[int] = set()
        pairs = []
        for h in self.hypotheses:
            for ci, (_, p) in enumerate(cands):
                dist = float(np.linalg.norm(p - h.position))
                if dist <= self.gate(p, cam):
                    pairs.append((dist, h.ident, ci))
        for _, ident, ci in sorted(pairs):
            if ident in assigned or ci in used:
                continue
            assigned[ident] = cands[ci]
            used.add(ci)
        by_ident = {h.ident: h for h in self.hypotheses}

        target_before = self.best()
        visible = {h.ident: self.expected_visible(h.position, frame) for h in self.hypotheses}
        for h in self.hypotheses:
            if h.ident in assigned:
                det, p = assigned[h.ident]
                n = h.total_hits + 1
                alpha = max(self.smoothing, 1.0 / n)
                h.position = h.position + alpha * (p - h.position)
                h.streak.append(det.score)
                h.total_hits, h.score_sum, h.misses, h.last_seen = n, h.score_sum + det.score, 0, frame.stamp
            elif visible[h.ident]:
                h.streak.clear()
                h.misses += 1

        # Positions claimed this frame: matched hypotheses and the ones born now.
        claimed = [by_ident[i].position for i in assigned]
        born: dict[int, tuple[Detection, np.ndarray]] = {}
        for ci in sorted(set(range(len(cands))) - used, key=lambda c: -cands[c][0].score):
            det, p = cands[ci]
            duplicate = any(np.linalg.norm(p - q) <= self.gate(p, cam) for q in claimed)
            if duplicate or self.locked:
                rejected.append(det)  # a split mask of an object already matched, or rule 5
                continue
            self.hypotheses.append(Hypothesis(self._next_id, p.copy(), [det.score], 1, det.score, 0, frame.stamp))
            claimed.append(p)
            born[self._next_id] = (det, p)
            self._next_id += 1

        self._prune()
        if not self.locked and self.lock_after is not None and self.confirmed(self.lock_after, self.lock_min_score):
            self.lock()
        target = self.best()

        chosen_det = chosen_pt = None
        for ident, (det, p) in {**assigned, **born}.items():
            if target is not None and ident == target.ident:
                chosen_det, chosen_pt = det, p
            else:
                rejected.append(det)
        was_visible = bool(target_before is not None and visible.get(target_before.ident, False))
        self.last_update = TrackUpdate(chosen_det, chosen_pt, tuple(rejected), was_visible)
        return self.last_update

    def _prune(self) -> None:
        keep = [h for h in self.hypotheses if h.ident == self.locked_id or h.misses < self.max_misses]
        keep.sort(key=lambda h: (h.ident != self.locked_id, tuple(-x for x in h.rank()), h.ident))
        self.hypotheses = keep[: self.max_hypotheses]
