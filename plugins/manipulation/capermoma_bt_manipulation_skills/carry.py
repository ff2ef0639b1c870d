"""The first steps of placing (trees/place.xml): choose where to drive, fold the arm, drive near the region.

Every step of the place subtree that carries the object is a :class:`CarryStep`: each tick it folds
the camera into the world model, checks that the run names a place target and that the object is
still in the hand (``dropped`` otherwise), then does its own part. A step whose part begins on the
tick after the previous step ended does nothing on its first tick but get ready, so each tick does
what the put-down did when it was one skill.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from capermoma_bt.framework.skill import InputPort, OutputPort, Skill, Status
from capermoma_bt.planning.execution import (
    CARRY_FOLLOWER,
    FAR_CLEARANCE,
    TIGHT_CLEARANCE,
    BaseMover,
    TrajectoryExecutor,
    scene_checker,
    whole_body_q,
)
from capermoma_bt.planning.grasp_motion import plan_carry_fold, stow_goal
from capermoma_bt.planning.navigator import NavStatus
from capermoma_bt.planning.tight_spots import backoff_pose
from capermoma_bt.reachability.place_spots import nearest_in_region, stop_near
from capermoma_bt.robot import hsrb_model
from capermoma_bt.robot.interface import Pose2D
from capermoma_bt.skilllib import (
    creep_report,
    grasp_sensing_on,
    hand_reading,
    held_body,
    kinematics,
    look_at,
    sense,
    still_holding,
    world_model,
)
from capermoma_bt.skilllib.ports import HELD_BODY

#: Why the place subtree fails (the first word of its message).
PLACE_FAILURES = (
    "no_place_target",
    "not_holding",
    "dropped",
    "place_unreachable",
    "place_motion",
    "drive_failed",
    "still_held",
    "not_placed",
)


class CarryStep(Skill):
    """A step of the place subtree: the checks of every tick, then :meth:`act`.

    Subclasses set ``phase`` (the words a ``dropped`` failure names), ``carrying`` (whether the
    object must still be in the hand) and implement ``act(model, target)``.
    """

    stage = "place"
    phase = ""
    carrying = True
    #: Whether this step reports the object creeping out of the fingers (the drives and the fold;
    #: not the put-down, where the support pushes on the object).
    watch_creep = False

    def start(self) -> None:
        self.model = world_model(self)
        self.first = True

    def target(self) -> dict[str, Any] | None:
        return self.context.params.get("place_target")

    def target_centre(self, target: dict[str, Any]) -> np.ndarray:
        return np.array([*np.asarray(target["center"], float)[:2], target["height"]], float)

    def failed(self, cause: str, detail: str) -> Status:
        if "failure" in self.all_ports():
            self.write("failure", cause)
        return self.fail(f"{cause}: {detail}")

    def step(self) -> Status:
        model = sense(self, self.model)
        target = self.target()
        if not target:
            return self.failed("no_place_target", "the run names no place target (params['place_target'])")
        state = self.robot.gripper_state() if self.carrying else None
        if state is not None and not still_holding(self, state):
            self.robot.stop_base()
            reading = f"; {hand_reading(self, state)}" if grasp_sensing_on(self.robot) else ""
            return self.failed("dropped", f"the object fell out of the hand ({self.phase}{reading})")
        if state is not None and self.watch_creep:
            creep = creep_report(self, state)
            if creep is not None:  # a sensed slip, before the drop: the width sinks, the weight stays
                self.log(f"the object creeps out of the fingers ({self.phase}): {creep * 1000:.0f} mm since the lift")
        first, self.first = self.first, False
        return self.act(model, target, first)

    def act(self, model: Any, target: dict[str, Any], first: bool) -> Status:
        raise NotImplementedError

    def stop(self, new_status: Status) -> None:
        if new_status != Status.SUCCESS:  # failed or halted: the base must not keep moving
            self.robot.stop_base()


class ExecuteStep(CarryStep):
    """A step that plans a joint path on its first tick (:meth:`plan`) and carries it out on the next ones."""

    #: Stop the executor (the base) when the path is done.
    stop_when_done = True

    def start(self) -> None:
        super().start()
        self.executor: TrajectoryExecutor | None = None

    def plan(self, model: Any, target: dict[str, Any]) -> TrajectoryExecutor | Status:
        raise NotImplementedError

    def act(self, model: Any, target: dict[str, Any], first: bool) -> Status:
        if first:
            planned = self.plan(model, target)
            if isinstance(planned, Status):
                return planned
            self.executor = planned
            return Status.RUNNING
        assert self.executor is not None
        if not self.executor.tick(self.now()):
            return Status.RUNNING
        if self.stop_when_done:
            self.executor.stop()
        return Status.SUCCESS

    def stop(self, new_status: Status) -> None:
        super().stop(new_status)
        if new_status != Status.SUCCESS and self.executor is not None:
            self.executor.stop()


class ChooseCarryStop(CarryStep):
    """Check the hand holds the object and choose the first stop near the place region (one tick)."""

    carrying = False
    ports = (
        InputPort("approach_distance", float, default=0.9, description="first stop this far from the region, m"),
        OutputPort("near_point", object, description="the region's point nearest the robot (x, y)"),
        OutputPort("stop", Pose2D, description="the first stop, on the circle around that point"),
        OutputPort("drive_seed", int, description="the planner seed of the drive to the stop (drawn here, first)"),
        HELD_BODY.output(),
    )

    def act(self, model: Any, target: dict[str, Any], first: bool) -> Status:
        robot = self.robot
        pose = robot.base_pose()
        centre = self.target_centre(target)
        # head for the region's part nearest the robot: a large region's centre may lie out of reach
        near = nearest_in_region((pose.x, pose.y), target["center"], target["size"], float(target.get("yaw", 0.0)))
        centre = np.array([*near, centre[2]])
        state = robot.gripper_state()
        if not still_holding(self, state):
            return self.fail("not_holding: nothing between the fingers")
        self.write("held_body", held_body(self, state))
        model.held_object = True
        self.write("near_point", near)
        self.write("stop", carry_stop(model, pose, near, self.read("approach_distance")))
        self.write("drive_seed", int(self.rng.integers(1 << 30)))
        return Status.SUCCESS


def carry_stop(model: Any, pose: Pose2D, near: np.ndarray, distance: float) -> Pose2D:
    """The stop ``distance`` from the region's point ``near``, the one the robot reaches soonest on the map.

    On the circle around that point (a support against a wall or in a corner has free sides only);
    with nothing reachable on the map yet, straight towards it (the map will grow on the way).
    """
    passable = ~model.grid.plan_blocked(hsrb_model.BASE_RADIUS + FAR_CLEARANCE, 0.0, False)
    stop = stop_near(near[:2], (pose.x, pose.y), passable, model.resolution, model.origin, distance=distance)
    if stop is None:
        away = np.array([pose.x, pose.y]) - near[:2]
        away /= max(float(np.linalg.norm(away)), 1e-9)
        xy = near[:2] + away * distance
        stop = np.array([xy[0], xy[1], math.atan2(-away[1], -away[0])])
    return Pose2D(float(stop[0]), float(stop[1]), float(stop[2]))


#: How far (m) the base backs away from the support, the arm still, before the arm folds.
FOLD_BACKOFF_M = 0.25
#: Configurations checked along that back-off.
FOLD_BACKOFF_CHECKS = 5


class FoldForCarry(ExecuteStep):
    """Back the base away from the support, then fold the arm for driving, the object resting on the lower finger.

    Folding where the grasp ended swings the hand down and in while the object is still over the
    support, a few centimetres above it: a tall support (the lift joint near its top, so the lift
    after closing was short) or a large object catches the surface or its edge and is pulled out of
    the fingers. Backing the base off first, the arm as it is, draws the object straight off the
    support at the height it was lifted to; where the base has no room (or the arm would hit
    something on the way), the arm folds where it stands.
    """

    phase = "carry pose"
    watch_creep = True
    stop_when_done = False
    ports = (HELD_BODY.input("from ChooseCarryStop", required=False),)

    def plan(self, model: Any, target: dict[str, Any]) -> TrajectoryExecutor:
        robot = self.robot
        q = whole_body_q(robot)
        check = scene_checker(robot, attached_body=self.read("held_body", None))
        backed = self._backed_off(model, q, check)
        if backed is not None:
            path = plan_carry_fold(kinematics(self), backed, check, self.rng)
            if path is not None:
                self.log(f"backing off {FOLD_BACKOFF_M:.2f} m from the support before folding the arm")
                return TrajectoryExecutor(robot, [q, *path])
            self.log("no collision-free carry motion after backing off: folding where the arm is")
        path = plan_carry_fold(kinematics(self), q, check, self.rng)
        if path is None:
            goal = stow_goal(q, lift=max(q["arm_lift_joint"], 0.1))
            self.log("no collision-free carry motion: folding directly")
            path = [q, goal]
        return TrajectoryExecutor(robot, path)

    def _backed_off(self, model: Any, q: dict[str, float], check: Any) -> dict[str, float] | None:
        """``q`` with the base :data:`FOLD_BACKOFF_M` back, the way there free for base and arm; or None."""
        pose = self.robot.base_pose()
        blocked = model.grid.plan_blocked(hsrb_model.BASE_RADIUS + TIGHT_CLEARANCE, 0.0, False)
        to = backoff_pose(pose, blocked, model.resolution, model.origin, distance=FOLD_BACKOFF_M)
        if to is None:
            return None
        dx, dy = to.x - q["odom_x_joint"], to.y - q["odom_y_joint"]
        for k in range(1, FOLD_BACKOFF_CHECKS + 1):
            f = k / FOLD_BACKOFF_CHECKS
            if not check({**q, "odom_x_joint": q["odom_x_joint"] + f * dx, "odom_y_joint": q["odom_y_joint"] + f * dy}):
                return None
        return {**q, "odom_x_joint": q["odom_x_joint"] + dx, "odom_y_joint": q["odom_y_joint"] + dy}


#: How often DriveNearPlace chooses a new stop when a drive fails (the map grew: the stop or the way is blocked).
NEW_STOPS = 3


class DriveNearPlace(CarryStep):
    """Drive (gently: an object in the hand) to the first stop, looking at the region; done within 1.1 m of it.

    A drive that fails (the stop or the way there blocked on the map as it grew) is driven again to
    a stop chosen anew on the map as it is now, up to :data:`NEW_STOPS` times.
    """

    phase = "go near"
    watch_creep = True
    ports = (
        InputPort("stop", Pose2D, description="where to drive (ChooseCarryStop)"),
        InputPort("near_point", object, description="the region's point to come near"),
        InputPort("drive_seed", int, required=False, description="the planner's seed (default: drawn now)"),
    )

    def act(self, model: Any, target: dict[str, Any], first: bool) -> Status:
        if first:
            seed = self.read("drive_seed", None)
            self.mover = BaseMover(
                self.robot,
                self.read("stop"),
                near_m=0.0,
                follower=CARRY_FOLLOWER,
                seed=int(self.rng.integers(1 << 30)) if seed is None else int(seed),
            )
            self.new_stops = 0
        look_at(self, self.target_centre(target))
        status, reason = self.mover.tick(self.now(), model.grid)
        near = np.asarray(self.read("near_point"), float)
        if status is NavStatus.FAILED:
            if self.new_stops >= NEW_STOPS:
                return self.fail(f"place_unreachable: cannot drive near the place target ({reason})")
            self.new_stops += 1
            first = self.read("stop")
            stop = carry_stop(model, self.robot.base_pose(), near, math.hypot(first.x - near[0], first.y - near[1]))
            self.log(f"drive near the place target failed ({reason}); a new stop at ({stop.x:.2f}, {stop.y:.2f})")
            self.robot.stop_base()
            self.mover = BaseMover(
                self.robot, stop, near_m=0.0, follower=CARRY_FOLLOWER, seed=int(self.rng.integers(1 << 30))
            )
            return Status.RUNNING
        pose = self.robot.base_pose()
        if status is NavStatus.RUNNING and not (
            self.mover.tight and math.hypot(pose.x - near[0], pose.y - near[1]) <= 1.1
        ):
            return Status.RUNNING
        self.robot.stop_base()
        return Status.SUCCESS
