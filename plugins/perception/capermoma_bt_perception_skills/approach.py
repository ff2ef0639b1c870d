"""Approach sampling (thesis §4.2.5): N goals on a circle around the target, go to the closest reachable."""

from __future__ import annotations

import math

import numpy as np

from capermoma_bt.framework.skill import Status
from capermoma_bt.mapping.costfield import distance_field
from capermoma_bt.planning.execution import BaseDriver
from capermoma_bt.planning.navigator import Navigator, NavStatus
from capermoma_bt.robot.interface import Pose2D
from capermoma_bt.skilllib import PerceivingSkill, drive, sense, world_model
from capermoma_bt.skilllib.ports import FACE_TARGET, TARGET_POINT

#: How much farther out than ``clearance`` a goal may go when the nearer one is blocked or cut off (m).
GOAL_STEPS_OUT = (0.0, 0.1, 0.2, 0.35, 0.5)


def approach_goals(
    center: np.ndarray, edge_distance: np.ndarray, directions: np.ndarray, clearance: float
) -> np.ndarray:
    """Goals ``(N, 3)``: beyond the furniture's edge along each direction, each facing the centre."""
    radius = edge_distance + clearance
    pts = center[None, :2] + radius[:, None] * directions
    heading = np.arctan2(center[1] - pts[:, 1], center[0] - pts[:, 0])
    return np.column_stack([pts, heading])


class Approach(PerceivingSkill):
    """Sample N goals around the target (radius from the table's extent), drive to the closest reachable one.

    Ports:
        target_point (in shared, optional): default: the tracker's estimate
        num_goals (in int = 10): goals sampled on the circle (thesis: N = 10)
        clearance (in float = 0.42): distance kept from the table's edge, metres (robot radius 0.30 + inflation 0.10 +
            margin)
        radius (in float = 0.0): fixed circle radius, metres (0: from the table's extent)
        new_view (in bool = False): skip goals within 0.4 m of earlier approach poses (a re-map wants another view)
        face_target (in shared = True): false: face the way, turn at the goal
        approach_pose (out Pose2D): the goal reached
    """

    stage = "mapping"

    shared_ports = (TARGET_POINT, FACE_TARGET)
    budget_s = 240.0

    def utility(self) -> float:
        """Worth approaching as much as the target is believed found (the world model's confidence)."""
        return world_model(self).confidence()

    def start(self) -> None:
        self.model = world_model(self)
        self.tried: set[int] = set()
        self.driver: BaseDriver | None = None
        self.goals: np.ndarray | None = None
        self.current = -1

    def _target(self) -> np.ndarray:
        est = self.model.target_estimate
        return np.asarray(est if est is not None else self.read("target_point"), float)

    def _choose(self) -> int | None:
        model = self.model
        target = self._target()
        n = self.read("num_goals")
        angles = 2.0 * math.pi * np.arange(n) / n
        dirs = np.column_stack([np.cos(angles), np.sin(angles)])
        fixed = self.read("radius")
        edge = np.full(n, fixed) if fixed > 0 else model.table_extent(target[:2], dirs)
        clearance = 0.0 if fixed > 0 else self.read("clearance")
        blocked = model.blocked()
        pose = self.robot.base_pose()
        robot_cell = model.grid.world_to_cell(np.array([pose.x, pose.y]))
        rings = [
            approach_goals(target, edge, dirs, clearance + extra) for extra in ((0.0,) if fixed > 0 else GOAL_STEPS_OUT)
        ]
        self.goals = rings[0].copy()
        self.why: dict[str, int] = {}
        # first the circle at the clearance, with paths on the navigation grid; when no goal there is
        # reachable (the table not yet mapped under the target, a wall or a chair close to its sides: a
        # table against a wall or in a corner), each goal moves farther out along its direction, and
        # then paths may also use the grid the navigator falls back to in narrow doorways
        # (robot radius + 2 cm)
        soft = ~blocked
        for use_rings, passable in ((rings[:1], soft), (rings, soft), (rings, ~model.blocked(hard=True))):
            # path length from the robot (from the nearest free cell when it stands inside fresh inflation)
            dist = distance_field(passable, robot_cell, model.resolution, start_search_m=0.8)
            costs = self._costs(use_rings, blocked, dist)
            if np.isfinite(costs).any():
                return int(np.argmin(costs))
        return None

    def _costs(self, rings: list[np.ndarray], blocked: np.ndarray, dist: np.ndarray) -> np.ndarray:
        """Per direction, the path length to its nearest usable goal among ``rings`` (inf: none); sets ``goals``."""
        model = self.model
        h, w = blocked.shape
        n = len(rings[0])
        costs = np.full(n, np.inf)
        self.why = {"blocked": 0, "unconnected": 0, "tried": 0}
        for i in range(n):
            if i in self.tried:
                self.why["tried"] += 1
                continue
            for ring in rings:
                r, c = model.grid.world_to_cell(ring[i, :2])
                if not (0 <= r < h and 0 <= c < w) or blocked[r, c]:
                    continue
                if self.read("new_view") and any(np.hypot(*(ring[i, :2] - q)) < 0.4 for q in model.approach_poses):
                    continue
                if np.isfinite(dist[r, c]):
                    self.goals[i] = ring[i]
                    costs[i] = dist[r, c]
                    break
            else:
                r, c = model.grid.world_to_cell(rings[0][i, :2])
                inside = 0 <= r < h and 0 <= c < w
                self.why["blocked" if not inside or blocked[r, c] else "unconnected"] += 1
        return costs

    def step(self) -> Status:
        model = sense(self, self.model)
        if self.driver is None:
            choice = self._choose()
            if choice is None:
                why = ", ".join(f"{v} {k}" for k, v in self.why.items() if v)
                return self.fail(
                    f"unreachable: none of the {self.read('num_goals')} approach goals is reachable "
                    f"({why}; each tried up to {GOAL_STEPS_OUT[-1]:.2f} m farther out)"
                )
            self.current = choice
            self.tried.add(choice)
            goal = self.goals[choice]
            target = self._target()
            face = target[:2] if self.read("face_target") else None
            self.driver = BaseDriver(
                self.robot, Navigator(Pose2D(*goal), face_point=face, seed=int(self.rng.integers(1 << 30)))
            )
        step = drive(self, self.driver, model)
        if step.status is NavStatus.ARRIVED:
            pose = self.robot.base_pose()
            model.approach_poses.append(np.array([pose.x, pose.y]))
            self.write("approach_pose", pose)
            return Status.SUCCESS
        if step.status is NavStatus.FAILED:
            self.log(f"approach goal {self.current} failed ({step.reason}); trying the next")
            self.driver = None
        return Status.RUNNING

    def stop(self, new_status: Status) -> None:
        self.robot.stop_base()
