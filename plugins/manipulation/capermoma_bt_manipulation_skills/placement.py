"""Base placement from the inverse reachability map (thesis §4.2.8), and driving the base there."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from capermoma_bt.framework.skill import Skill, Status
from capermoma_bt.geometry import wrap_angle
from capermoma_bt.planning.execution import TIGHT_CLEARANCE, BaseMover
from capermoma_bt.planning.navigator import NavStatus
from capermoma_bt.planning.tight_spots import shifted_goal
from capermoma_bt.robot import hsrb_model
from capermoma_bt.robot.interface import Pose2D
from capermoma_bt.skilllib import rank_base_placements, sense, world_model
from capermoma_bt.skilllib.ports import ARM_SEED, BASE_GOAL, FAILURES, FINAL_POSE, GOAL, GRASP, GRASP_INDEX, GRASPS

#: Failures that say "this base pose was wrong for this grasp" (re-plan the placement).
PLACEMENT_FAILURES = ("ik_failed", "plan_failed", "collision", "timeout")
#: A base pose this close (m, rad) to one that failed for the same grasp counts as the same.
SAME_BASE_M, SAME_BASE_RAD = 0.08, 0.3


def excluded(failures: Sequence[dict[str, Any]] | None) -> tuple[set[int], list[tuple[int, Pose2D]]]:
    """Grasp indices to skip altogether, and (grasp index, base pose) pairs that failed.

    A grasp that failed for a reason other than its placement (missed, slipped...) is dropped; one
    whose placement failed twice is dropped too; a single placement failure drops only that base pose.
    """
    drop: set[int] = set()
    bases: list[tuple[int, Pose2D]] = []
    count: dict[int, int] = {}
    for f in failures or ():
        gi = int(f.get("grasp_index", -1))
        if gi < 0:
            continue
        if f.get("reason") in PLACEMENT_FAILURES and f.get("base") is not None:
            bases.append((gi, f["base"]))
            count[gi] = count.get(gi, 0) + 1
            if count[gi] >= 2:
                drop.add(gi)
        else:
            drop.add(gi)
    return drop, bases


def _same_base(a: Pose2D, b: Pose2D) -> bool:
    return math.hypot(a.x - b.x, a.y - b.y) < SAME_BASE_M and abs(wrap_angle(a.theta - b.theta)) < SAME_BASE_RAD


class PlanBasePlacement(Skill):
    """Choose the best (base pose, grasp) pair: inverse reachability, footprint on the map, path cost.

    Ports:
        grasps (in shared): from SynthesizeGrasps
        failures (in shared, optional): their grasps or base poses are skipped
        mode (in str = "reachability"): 'reachability', or 'none' (ablation: stay where the approach ended, best grasp)
        min_dist (in float = 0.25): closest base-to-object distance, metres
        max_dist (in float = 1.0): farthest base-to-object distance, metres
        base_goal (out shared): the chosen grasp's
        grasp (out shared): the chosen one (maybe the flipped twin of an input)
        grasp_index (out shared): the chosen one
        arm_seed (out shared): those of the reachability cell
    """

    stage = "placement"
    shared_ports = (GRASPS, FAILURES, BASE_GOAL, GRASP, GRASP_INDEX, ARM_SEED)
    budget_s = 10.0

    def step(self) -> Status:
        grasps = list(self.read("grasps") or [])
        if not grasps:
            return self.fail("no_grasps: the grasp list is empty")
        drop, bad_bases = excluded(self.read("failures", None))
        open_idx = [i for i in range(len(grasps)) if i not in drop]
        if not open_idx:
            return self.fail(f"no_grasps_left: all {len(grasps)} grasps failed")
        mode = self.read("mode")
        if mode == "none":
            return self._stay(grasps, open_idx)
        if mode != "reachability":
            return self.fail(f"mode must be 'reachability' or 'none', not {mode!r}")
        model = world_model(self)
        sense(self, model)
        result = rank_base_placements(
            self,
            model,
            [grasps[i] for i in open_idx],
            target_xyz=np.mean([g.center for g in grasps], axis=0),
            min_dist=self.read("min_dist"),
            max_dist=self.read("max_dist"),
            max_ranked=80,
        )
        if result.best is None:
            return self.fail(f"no_placement: {result.reason} ({result.stats})")
        for choice in result.ranked:
            gi = open_idx[choice.grasp_index]
            if any(g == gi and _same_base(choice.base, b) for g, b in bad_bases):
                continue
            self.write("base_goal", choice.base)
            self.write("grasp", choice.grasp)
            self.write("grasp_index", gi)
            self.write("arm_seed", dict(choice.arm_seed))
            self.log(
                f"base at ({choice.base.x:.2f}, {choice.base.y:.2f}, {choice.base.theta:.2f}) for grasp {gi} "
                f"(score {choice.score:.2f}, reach {choice.reach:.2f}, path {choice.path_cost:.2f} m; "
                f"{result.stats['free']} free of {result.stats['proposals']} proposals)"
            )
            return Status.SUCCESS
        return self.fail(f"no_placement: every ranked placement failed before ({len(result.ranked)} ranked)")

    def _stay(self, grasps: list, open_idx: list[int]) -> Status:
        best = max(open_idx, key=lambda i: grasps[i].score)
        self.write("base_goal", self.robot.base_pose())
        self.write("grasp", grasps[best])
        self.write("grasp_index", best)
        self.write("arm_seed", {})
        self.log(f"no reachability analysis: grasp {best} (score {grasps[best].score:.2f}) from where the base stands")
        return Status.SUCCESS


class MoveToPlacement(Skill):
    """Drive to a base placement, the last metre on a tight grid (placements lie close to furniture)."""

    stage = "navigation"
    ports = (
        GOAL.input(),
        FINAL_POSE.output(),
    )
    budget_s = 90.0

    def start(self) -> None:
        self.model = world_model(self)
        self.mover: BaseMover | None = None
        self.goal: Pose2D = self.read("goal")
        self.shifted = False

    def step(self) -> Status:
        model = sense(self, self.model)
        goal = self.goal
        pose = self.robot.base_pose()
        if self.mover is None:
            if math.hypot(goal.x - pose.x, goal.y - pose.y) < 0.01 and abs(goal.theta - pose.theta) < 0.02:
                self.write("final_pose", pose)
                return Status.SUCCESS
            self.mover = BaseMover(self.robot, goal, seed=int(self.rng.integers(1 << 30)))
        status, reason = self.mover.tick(self.now(), model.grid)
        if status is NavStatus.ARRIVED:
            self.write("final_pose", self.robot.base_pose())
            return Status.SUCCESS
        if status is NavStatus.FAILED:
            if reason == "goal_blocked" and not self.shifted:
                self.shifted = True
                tight = model.grid.plan_blocked(hsrb_model.BASE_RADIUS + TIGHT_CLEARANCE, 0.0, False)
                moved = shifted_goal(goal, tight, model.resolution, model.origin)
                if moved is not None:
                    self.log(
                        f"goal ({goal.x:.2f}, {goal.y:.2f}) blocked on the map now; "
                        f"standing {math.hypot(moved.x - goal.x, moved.y - goal.y) * 100:.0f} cm off it"
                    )
                    self.goal = moved
                    self.mover = None
                    self.robot.stop_base()
                    return Status.RUNNING
            return self.fail(f"unreachable: {reason}")
        return Status.RUNNING

    def stop(self, new_status: Status) -> None:
        self.robot.stop_base()
