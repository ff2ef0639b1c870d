"""Search for a lost target from search spots around where it was, and from where the robot stands.

A target that slipped out of the hand, fell off the table and rolled away is no longer where its map
says it is: :class:`MapObject`'s re-acquisition looks for it only near its last estimate and fails
with ``target_lost``; one hidden behind other objects from the robot's view fails the same way.
:class:`SearchTarget` then drives to search spots on a ring around the last estimate, on the robot's
own map, looking at that point on the way, and sweeps the head at each, facing it: the gaze watched
that point from where the robot stands for 10 s before the target counted as lost (it lies below the
camera's view, or behind the clutter on the table), so other sides of its table see more than a sweep
here. When no spot is left (none reachable, or ``max_spots`` visited; ``spots_first`` false: before
the spots), it turns the head through a grid of pan and tilt angles where it stands, far and near,
down to the floor beside the robot. It detects on every frame, takes the target again wherever it lies
within ``radius`` of where it was last known, and forgets the target's old map, so that the next
MapObject maps it where it is now.
"""

from __future__ import annotations

import numpy as np

from capermoma_bt.framework.skill import InputPort, OutputPort, Status
from capermoma_bt.mapping.costfield import distance_field
from capermoma_bt.planning.execution import BaseDriver
from capermoma_bt.planning.head import solve_head
from capermoma_bt.planning.navigator import Navigator, NavStatus
from capermoma_bt.robot import hsrb_model
from capermoma_bt.robot.interface import Pose2D
from capermoma_bt.skilllib import HeadSkill, drive, sense
from capermoma_bt.skilllib.ports import CONFIRMATIONS

from .approach import approach_goals

#: Directions of the ring of search spots around the last estimate.
SPOT_DIRECTIONS = 8
#: How much farther out than ``spot_clearance`` a spot may go when the nearer one is blocked (m).
SPOT_STEPS_OUT = (0.0, 0.2, 0.4)
#: A spot closer than this to a place already swept from adds no view (m).
SPOT_SEPARATION = 0.6


def sweep_poses(pans: list[float], tilts: list[float]) -> list[tuple[float, float]]:
    """Head poses ``(pan, tilt)`` row by row, each row reversed from the last (no long swings back).

    Args:
        pans: pan angles of a row, radians.
        tilts: one row per tilt, radians, in the order they are swept.
    """
    poses: list[tuple[float, float]] = []
    for i, tilt in enumerate(tilts):
        row = pans if i % 2 == 0 else list(reversed(pans))
        poses.extend((float(p), float(tilt)) for p in row)
    return poses


def parse_angles(text: str, joint: str) -> list[float]:
    """Comma-separated angles (radians), each clipped to ``joint``'s limits.

    Raises:
        ValueError: when ``text`` holds no number, or one that is not a number.
    """
    lo, hi = hsrb_model.joint_limits(joint)
    values = [float(v) for v in text.split(",") if v.strip()]
    if not values:
        raise ValueError(f"no angles in {text!r}")
    return [float(np.clip(v, lo, hi)) for v in values]


def search_spots(
    centre: np.ndarray, edge_distance: np.ndarray, directions: np.ndarray, clearance: float
) -> list[np.ndarray]:
    """Candidate spots ``(N, 3)`` per step out of :data:`SPOT_STEPS_OUT`, each facing ``centre``.

    Args:
        centre: where the target was last known (map frame, metres; x and y are used).
        edge_distance: per direction, the distance from ``centre`` to the furniture's edge (m).
        directions: unit vectors ``(N, 2)`` of the ring.
        clearance: distance kept from the edge, metres.
    """
    return [approach_goals(centre, edge_distance, directions, clearance + extra) for extra in SPOT_STEPS_OUT]


class SearchTarget(HeadSkill):
    """Sweep the head at search spots around the last estimate, then here, until the lost target is seen again."""

    stage = "mapping"

    ports = (
        InputPort(
            "radius",
            float,
            default=2.5,
            description="detections within this distance of the last estimate (floor plane, m) may be the target",
        ),
        CONFIRMATIONS.input(default=3),
        InputPort(
            "pans",
            str,
            default="0,0.8,1.6,-0.8,-1.6,-2.4,-3.2",
            description="head pan angles of each sweep row, comma-separated radians",
        ),
        InputPort(
            "tilts",
            str,
            default="-0.55,-0.95,-0.25",
            description="head tilt of each row, comma-separated radians (-0.95 looks at the floor beside the robot)",
        ),
        InputPort("dwell_s", float, default=0.6, description="time the head holds each pose once there, sim s"),
        InputPort(
            "confirm_s",
            float,
            default=3.0,
            description="how long the head holds still, at most, for something that may be the target, sim s",
        ),
        InputPort(
            "spots_first",
            bool,
            default=True,
            description=(
                "drive to the search spots (looking at the last estimate on the way) before sweeping the head here;"
                " false: sweep here first"
            ),
        ),
        InputPort(
            "max_spots",
            int,
            default=4,
            description="search spots around the last estimate to drive to when the sweep here fails (0: stay)",
        ),
        InputPort(
            "spot_clearance",
            float,
            default=0.5,
            description="distance of a search spot from the furniture's edge, metres (robot radius + margin)",
        ),
        InputPort(
            "spot_pans",
            str,
            default="-1.4,-0.7,0,0.7,1.4",
            description="head pan angles of each sweep row at a search spot (0 faces the last estimate), radians",
        ),
        InputPort(
            "spot_tilts",
            str,
            default="-0.45,-0.85",
            description="head tilt of each row at a search spot: the table top, then the floor before it, radians",
        ),
        OutputPort("target_point", object, description="where the target was found (map frame, metres)"),
    )
    budget_s = 240.0

    def start(self) -> None:
        super().start()
        self.robot.stop_base()
        pans = parse_angles(self.read("pans"), "head_pan_joint")
        tilts = parse_angles(self.read("tilts"), "head_tilt_joint")
        self.here_poses = sweep_poses(pans, tilts)
        self.poses = self.here_poses
        self.spot_poses = sweep_poses(
            parse_angles(self.read("spot_pans"), "head_pan_joint"),
            parse_angles(self.read("spot_tilts"), "head_tilt_joint"),
        )
        self.swept = 0  # head poses swept so far, all places together
        self.index = -1
        self.arrived_at: float | None = None
        self.confirming_since: float | None = None
        self.held = -1  # the pose at which the head last held still for a possible target
        # the target may have rolled off its table: forget its map and lock, take it again in a wide circle
        self.model.mapper.reset()
        self.model.map_published = False
        self.model.reacquire(radius=self.read("radius"), confirmations=self.read("confirmations"))
        last = self.model.target_estimate  # where it was last known (the re-acquisition's centre)
        self.centre = None if last is None else np.asarray(last, float).copy()
        pose = self.robot.base_pose()
        self.swept_from: list[np.ndarray] = [np.array([pose.x, pose.y])]
        self.tried_spots: set[int] = set()
        self.spots_visited = 0
        self.driver: BaseDriver | None = None
        # the gaze watched the last estimate from here for 10 s before the target counted as lost: other
        # sides of its table see more than a sweep here, which is kept for when no search spot is left
        self.here_swept = not self.read("spots_first")
        if self.here_swept or not self._go_to_next_spot():
            self._sweep_here()

    def _sweep_here(self) -> None:
        """Start the wide sweep (``pans`` x ``tilts``) where the robot stands now."""
        self.here_swept = True
        self.poses, self.index, self.held = self.here_poses, -1, -1
        self._next_pose()

    def _next_pose(self) -> bool:
        self.index += 1
        if self.index >= len(self.poses):
            return False
        self.swept += 1
        pan, tilt = self.poses[self.index]
        self.robot.command_joints({"head_pan_joint": pan, "head_tilt_joint": tilt})
        self.arrived_at = None
        return True

    def step(self) -> Status:
        model = sense(self, self.model)
        now = self.now()
        if model.tracker.locked:
            point = np.asarray(model.target_estimate, float)
            self.write("target_point", point)
            where = "on the way to a search spot" if self.driver is not None else f"head pose {self.index + 1}"
            self.log(f"target found again at {np.round(point, 3).tolist()} ({where})")
            return Status.SUCCESS
        if self.driver is not None:
            return self._drive_step(model)
        if model.target_in_view and self.held != self.index:
            # something that may be the target is in view: hold the head (once per pose) and let it confirm
            if self.confirming_since is None:
                self.confirming_since = now
            if now - self.confirming_since < self.read("confirm_s"):
                return Status.RUNNING
            self.held = self.index
        self.confirming_since = None
        if self.arrived_at is None:
            if self.robot.joints_moving():
                return Status.RUNNING
            self.arrived_at = now
        if now - self.arrived_at < self.read("dwell_s"):
            return Status.RUNNING
        if not self._next_pose():
            if self._go_to_next_spot():
                return Status.RUNNING
            if not self.here_swept:
                self._sweep_here()
                return Status.RUNNING
            where = "here" if self.spots_visited == 0 else f"here and at {self.spots_visited} search spots"
            return self.fail(f"target_lost: not seen from {self.swept} head poses {where}")
        return Status.RUNNING

    def _drive_step(self, model) -> Status:
        """One tick on the way to a search spot, the head on the last estimate; a sweep there on arrival."""
        assert self.driver is not None and self.centre is not None
        q = self.robot.joint_positions()
        pan, tilt = solve_head(
            self.centre,
            self.robot.base_pose(),
            q["arm_lift_joint"],
            (q["head_pan_joint"], q["head_tilt_joint"]),
            kin=self.kin,
        )
        self.robot.command_joints({"head_pan_joint": pan, "head_tilt_joint": tilt})
        step = drive(self, self.driver, model)
        if step.status is NavStatus.RUNNING:
            return Status.RUNNING
        self.driver = None
        if step.status is NavStatus.ARRIVED:
            pose = self.robot.base_pose()
            self.swept_from.append(np.array([pose.x, pose.y]))
            self.spots_visited += 1
            self.log(f"search spot {self.spots_visited} reached at ({pose.x:.2f}, {pose.y:.2f}): sweeping the head")
            self.poses, self.index, self.held = self.spot_poses, -1, -1
            self._next_pose()
            return Status.RUNNING
        self.log(f"search spot unreachable ({step.reason}); trying the next")
        if self._go_to_next_spot():
            return Status.RUNNING
        if not self.here_swept:
            self.log("no search spot left: sweeping the head here")
            self._sweep_here()
            return Status.RUNNING
        where = "here" if self.spots_visited == 0 else f"here and at {self.spots_visited} search spots"
        return self.fail(f"target_lost: not seen from {self.swept} head poses {where}")

    def _go_to_next_spot(self) -> bool:
        """Start driving to the nearest reachable search spot not yet tried; False when none is left."""
        if self.centre is None or self.spots_visited >= self.read("max_spots"):
            return False
        model = self.model
        angles = 2.0 * np.pi * np.arange(SPOT_DIRECTIONS) / SPOT_DIRECTIONS
        dirs = np.column_stack([np.cos(angles), np.sin(angles)])
        edge = model.table_extent(self.centre[:2], dirs)
        rings = search_spots(self.centre, edge, dirs, self.read("spot_clearance"))
        blocked = model.blocked()
        h, w = blocked.shape
        pose = self.robot.base_pose()
        robot_cell = model.grid.world_to_cell(np.array([pose.x, pose.y]))
        dist = distance_field(~blocked, robot_cell, model.resolution, start_search_m=0.8)
        best: tuple[float, int, np.ndarray] | None = None
        for i in range(SPOT_DIRECTIONS):
            if i in self.tried_spots:
                continue
            for ring in rings:
                spot = ring[i]
                r, c = model.grid.world_to_cell(spot[:2])
                if not (0 <= r < h and 0 <= c < w) or blocked[r, c] or not np.isfinite(dist[r, c]):
                    continue
                if any(np.hypot(*(spot[:2] - q)) < SPOT_SEPARATION for q in self.swept_from):
                    break  # this side was seen from there already
                if best is None or dist[r, c] < best[0]:
                    best = (float(dist[r, c]), i, spot)
                break
        if best is None:
            return False
        _, i, spot = best
        self.tried_spots.add(i)
        self.log(f"not seen from here: searching from spot ({spot[0]:.2f}, {spot[1]:.2f}), facing the last estimate")
        self.driver = BaseDriver(
            self.robot,
            Navigator(Pose2D(*spot), face_point=self.centre[:2], seed=int(self.rng.integers(1 << 30))),
        )
        return True

    def stop(self, new_status: Status) -> None:
        self.robot.stop_base()
