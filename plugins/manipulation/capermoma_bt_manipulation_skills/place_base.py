"""Where to stand for the put-down (trees/place.xml): rank base poses, drive to one, plan the arm from it.

A base pose that fails (the drive, or the arm's motion from it) gives way to the next ranked one:
the subtree's RecoveryNode runs :class:`NextPlacement` when the failure's cause is ``drive_failed``
or ``place_motion``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from capermoma_bt.framework.skill import InOutPort, InputPort, OutputPort, Status
from capermoma_bt.grasping import GraspCandidate
from capermoma_bt.grasping.placing import place_poses
from capermoma_bt.perception.projection import depth_to_points
from capermoma_bt.planning.execution import CARRY_FOLLOWER, BaseMover, scene_checker, whole_body_q
from capermoma_bt.planning.grasp_motion import MotionFailure, plan_place_motion
from capermoma_bt.planning.navigator import NavStatus
from capermoma_bt.reachability.place_spots import free_spots, region_spots
from capermoma_bt.skilllib import kinematics, look_at, rank_base_placements
from capermoma_bt.skilllib.ports import FAILURE, HELD_BODY, SUPPORT_HEIGHT
from capermoma_bt_manipulation_skills.carry import CarryStep

#: Spots are kept this far inside the region's border (m): the judge and the check allow ~2-3 cm beyond.
SPOT_MARGIN = 0.03
#: Score given up per metre between a spot and the region's centre: the centre wins among equals.
CENTRE_PREFERENCE = 1.0
#: The pre-place pose lies this far above the place pose (m).
PREPLACE_HEIGHT = 0.06
#: No plan from a base pose: the head moves (PlanPutDown._replan) and waits at least this long (sim s),
#: then the arm is planned again (the hand moves only through space seen free, docs/robot.md "Sensing").
LOOK_BEFORE_REPLAN_S = 1.0


class PlanPlaceBase(CarryStep):
    """Look at the region for a second (the map fills), then rank base poses that reach a free spot in it.

    Ports:
        grasp (in object): the grasp the object is held with (GraspObject's held_grasp)
        support_height (in shared): the one it was picked from
        placements (out object): the ranked base placements (reachability), best first
    """

    phase = "plan base"
    shared_ports = (SUPPORT_HEIGHT,)

    def act(self, model: Any, target: dict[str, Any], first: bool) -> Status:
        if first:
            return Status.RUNNING
        centre = self.target_centre(target)
        look_at(self, centre)
        if self.elapsed() < 1.0:  # a second of looking at the surface fills the map
            return Status.RUNNING
        grasp = self.read("grasp")
        surface = float(target["height"])
        radius = 0.5 * float(grasp.width) + 0.02
        cands = []
        for spot in self._spots(model, target, surface, radius):
            penalty = CENTRE_PREFERENCE * float(np.linalg.norm(spot - centre[:2]))
            for T in place_poses(grasp, self.read("support_height"), spot, surface):
                cands.append(
                    GraspCandidate(
                        pose=T,
                        width=grasp.width,
                        score=1.0 - penalty,
                        approach=T[:3, 2].copy(),
                        antipodal_quality=1.0,
                        details=dict(grasp.details),
                    )
                )
        result = rank_base_placements(
            self,
            model,
            cands,
            target_xyz=centre,
            max_dist=1.0 + 0.5 * float(np.hypot(*np.asarray(target["size"], float)[:2])),
            consider_flipped=False,
            max_ranked=10,
        )
        if result.best is None:
            return self.fail(f"place_unreachable: no base pose reaches the place target ({result.reason})")
        spot = result.best.grasp.pose[:2, 3]
        self.log(f"place base: {len(cands)} candidates; best palm over ({spot[0]:.2f}, {spot[1]:.2f})")
        self.write("placements", list(result.ranked))
        return Status.SUCCESS

    def _spots(self, model: Any, target: dict[str, Any], surface: float, radius: float) -> np.ndarray:
        """Candidate put-down spots over the whole region, without those the camera sees taken."""
        spots = region_spots(target["center"], target["size"], float(target.get("yaw", 0.0)), margin=SPOT_MARGIN)
        frame = model.frame
        points = depth_to_points(frame, stride=2) if frame is not None else None
        free = free_spots(spots, points, surface, radius)
        if not free.any():
            self.log(f"every one of the {len(spots)} spots looks taken: trying them all")
            return spots
        return spots[free]


class NextPlacement(CarryStep):
    """Take the next ranked base placement; fail ``place_unreachable`` when none is left."""

    carrying = False
    ports = (
        InOutPort("placements", object, description="the ranked placements left (PlanPlaceBase)"),
        InputPort("reason", str, required=False, description="why the last placement failed ('' for the first)"),
        OutputPort("placement", object, description="the placement to try (a reachability BasePlacement)"),
    )

    def act(self, model: Any, target: dict[str, Any], first: bool) -> Status:
        why = self.read("reason", None) or None
        if why:
            self.log(f"place base failed: {why}; trying the next")
        ranked = list(self.read("placements") or [])
        if not ranked:
            return self.fail(f"place_unreachable: every base pose for the place target failed ({why})")
        self.write("placement", ranked.pop(0))
        self.write("placements", ranked)
        return Status.SUCCESS


class CarryToPlacement(CarryStep):
    """Drive (gently) to the placement's base pose, looking at the region; fails ``drive_failed``.

    Ports:
        placement (in object): the base placement to drive to (NextPlacement)
        failure (out shared): drive_failed, dropped, ...
        reason (out str): why the drive failed, for the next placement's log
    """

    phase = "drive"
    watch_creep = True
    shared_ports = (FAILURE,)

    def act(self, model: Any, target: dict[str, Any], first: bool) -> Status:
        if first:
            self.mover = BaseMover(
                self.robot, self.read("placement").base, seed=int(self.rng.integers(1 << 30)), follower=CARRY_FOLLOWER
            )
            return Status.RUNNING
        look_at(self, self.target_centre(target))
        status, reason = self.mover.tick(self.now(), model.grid)
        if status is NavStatus.RUNNING:
            return Status.RUNNING
        if status is NavStatus.FAILED:
            self.write("reason", f"drive failed ({reason})")
            return self.failed("drive_failed", f"drive failed ({reason})")
        return Status.SUCCESS


class PlanPutDown(CarryStep):
    """Plan the arm from where the base stands: pre-place IK above the place pose, straight down, a free path."""

    phase = "drive"
    ports = (
        InputPort("placement", object, description="the base placement reached (its palm pose and IK seed)"),
        HELD_BODY.input(required=False),
        OutputPort("preplace_path", object, description="joint path to the pre-place configuration"),
        OutputPort("descend_path", object, description="joint path straight down to the place pose"),
        FAILURE.output("place_motion, dropped, ..."),
        OutputPort("reason", str, description="why no motion was found, for the next placement's log"),
    )

    def start(self) -> None:
        super().start()
        self.wait_until: float | None = None  # the head moves (see _replan), the plan waits until then
        self.look_point: np.ndarray | None = None
        self.replanned: set[str] = set()

    def act(self, model: Any, target: dict[str, Any], first: bool) -> Status:
        if self.wait_until is not None:
            if self.look_point is not None:
                look_at(self, self.look_point)
            if self.now() < self.wait_until or self.robot.joints_moving():
                return Status.RUNNING
            self.wait_until = None
        robot = self.robot
        choice = self.read("placement")
        q = whole_body_q(robot)
        motion = plan_place_motion(
            kinematics(self),
            q,
            robot.base_pose(),
            choice.grasp.pose,
            scene_checker(robot, attached_body=self.read("held_body", None)),
            self.rng,
            arm_seed=choice.arm_seed,
            preplace_height=PREPLACE_HEIGHT,
        )
        if isinstance(motion, MotionFailure):
            if self._replan(motion.detail, q, choice.grasp.pose):
                return Status.RUNNING
            self.write("reason", motion.detail)
            return self.failed(motion.reason, motion.detail)
        self.write("preplace_path", motion.path)
        self.write("descend_path", motion.descend)
        return Status.SUCCESS

    def _replan(self, detail: str, q: dict[str, float], place_pose: np.ndarray) -> bool:
        """Move the head so that a plan from this base pose may succeed, once per cause; False: none left.

        The arm's present configuration collides with the robot itself: the head, turned down to the
        region on the way, stands in the carried hand's way; it is raised (level, pan as it is). No free
        path to the pre-place pose: the space between the hand and it may be unseen (unknown voxels block
        the hand); the head looks there and the map fills.
        """
        if detail.startswith("the arm's present configuration collides") and "head" not in self.replanned:
            self.replanned.add("head")
            self.look_point = None
            self.robot.command_joints({"head_pan_joint": q["head_pan_joint"], "head_tilt_joint": 0.0})
            self.log("the arm's configuration collides with the robot itself: raising the head, then planning again")
        elif detail.startswith("no collision-free path") and "unseen" not in self.replanned:
            self.replanned.add("unseen")
            palm = kinematics(self).fk(q, "hand_palm_link")[:3, 3]
            pre = np.asarray(place_pose, float)[:3, 3] + np.array([0.0, 0.0, PREPLACE_HEIGHT])
            self.look_point = 0.5 * (palm + pre)
            look_at(self, self.look_point)
            self.log("no free path to the pre-place pose yet: looking between the hand and it, then planning again")
        else:
            return False
        self.wait_until = self.now() + LOOK_BEFORE_REPLAN_S
        return True
