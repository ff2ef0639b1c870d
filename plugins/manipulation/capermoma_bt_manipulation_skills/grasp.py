"""Grasp execution (thesis §4.2.9 and the fault tolerance it left as future work), and stowing the arm."""

from __future__ import annotations

import numpy as np

from capermoma_bt.framework.skill import InputPort, Skill, Status
from capermoma_bt.grasping import GraspCandidate
from capermoma_bt.grasping.pads import centred_on_pads, pad_center_depth
from capermoma_bt.planning.arm_motion import cartesian_approach, plan_joint_path
from capermoma_bt.planning.execution import ARM, TIGHT_CLEARANCE, TrajectoryExecutor, scene_checker, whole_body_q
from capermoma_bt.planning.grasp_motion import MotionFailure, plan_grasp_motion
from capermoma_bt.planning.postures import STOW_POSE
from capermoma_bt.planning.tight_spots import backoff_pose
from capermoma_bt.robot import hsrb_model
from capermoma_bt.skilllib import (
    closed_on_object,
    hand_reading,
    kinematics,
    lifted_object,
    ready_to_tare,
    sense,
    tare_wrist,
    weighed_grip,
    world_model,
)
from capermoma_bt.skilllib.ports import ARM_SEED, FAILURE, GRASP, SUPPORT_HEIGHT
from capermoma_bt.skilllib.services import planner_fails

#: How far the tracked target may be from the planned grasp before the grasp is called off (m).
MOVED_DISTANCE = 0.06
#: A fold counts as stalled when, this long past its planned end (s), no arm joint moved by
#: STALL_RAD within the last STALL_WINDOW_S.
STALL_AFTER_S, STALL_WINDOW_S, STALL_RAD = 2.0, 1.0, 0.01


class GraspObject(Skill):
    """Pre-grasp (whole-body IK + OMPL), approach along the palm's +z, close with limited force, lift, verify.

    Ports:
        grasp (in shared): the one to execute
        arm_seed (in shared, optional):
        pregrasp_distance (in float = 0.1): pre-grasp offset back along the approach, m
        base_motion (in float = 0.12): how far the IK may move the base from where it stands, m (0: arm only)
        approach_speed (in float = 0.2): approach speed as a fraction of the limits
        force (in float = 12.0): closing force, newtons
        lift (in float = 0.08): lift height after closing, m (>= 0.05)
        plan_time (in float = 1.0): OMPL budget for the pre-grasp motion, s of compute
        support_height (in shared, optional): the closed fingertips stay above it
        centre_on_pads (in bool = True): back the palm off so that the closed pads meet the grasp's closing centre
        weigh_grip (in bool = True): with grasp sensing, after the lift squeeze at least with the force the
            weight measured on the wrist needs (grasping.grasp_state.grip_force_for_weight)
        held_grasp (out object): the grasp as executed: palm pose at closing, object centre, width between the fingers
            (for placing)
        failure (out shared): ik_failed, plan_failed, collision, missed, slipped or object_moved
    """

    stage = "grasp"
    shared_ports = (GRASP, ARM_SEED, SUPPORT_HEIGHT, FAILURE)
    budget_s = 60.0

    def start(self) -> None:
        self.phase = "open"
        self.executor: TrajectoryExecutor | None = None
        self.phase_t = self.now()
        self.write("failure", "")
        self.robot.open_gripper(hsrb_model.GRIPPER_MAX_OPENING)

    def _failed(self, reason: str, detail: str) -> Status:
        self.write("failure", reason)
        return self.fail(f"{reason}: {detail}")

    def step(self) -> Status:
        robot = self.robot
        if self.phase == "open":
            if robot.gripper_state().moving and self.now() - self.phase_t < 3.0:
                return Status.RUNNING
            if not ready_to_tare(self, self.phase_t) and self.now() - self.phase_t < 3.0:
                return Status.RUNNING
            tare_wrist(self)  # with grasp sensing: zero the wrist sensor, the hand empty and still
            return self._plan()
        if self.phase in ("pregrasp", "approach"):
            assert self.executor is not None
            if not self.executor.tick(self.now()):
                return Status.RUNNING
            self.executor.stop()
            if self.phase == "pregrasp":
                self.executor = TrajectoryExecutor(
                    self.robot, self.approach_path, speed_scale=self.read("approach_speed")
                )
                self.phase = "approach"
                return Status.RUNNING
            robot.close_gripper(self.read("force"))
            self.phase, self.phase_t = "close", self.now()
            return Status.RUNNING
        if self.phase == "close":
            state = robot.gripper_state()
            if state.moving and self.now() - self.phase_t < 4.0:
                return Status.RUNNING
            if not closed_on_object(self, state):
                return self._failed(
                    "missed", f"nothing between the fingers after closing ({hand_reading(self, state)})"
                )
            # where the hand holds it, from the arm's own pose (proprioception) and the closed width
            self.palm_at_close = robot.link_pose("hand_palm_link")
            self.width_at_close = float(state.width)
            q = robot.joint_positions()
            lo, hi = hsrb_model.joint_limits("arm_lift_joint")
            lift = max(self.read("lift"), 0.05)
            robot.command_joints({"arm_lift_joint": min(q["arm_lift_joint"] + lift, hi)}, speed_scale=0.5)
            self.phase, self.phase_t = "lift", self.now()
            return Status.RUNNING
        if self.phase == "lift":
            if robot.joints_moving() and self.now() - self.phase_t < 5.0:
                return Status.RUNNING
            if self.now() - self.phase_t < 1.0:  # let a slipping object show itself
                return Status.RUNNING
            state = robot.gripper_state()
            if not lifted_object(self, state):
                return self._failed("slipped", f"the object slipped while lifting ({hand_reading(self, state)})")
            world_model(self).held_object = True
            self._grip_for_weight()
            held = self._held_grasp()
            self.write("held_grasp", held)
            self.services["held_grasp"] = {"grasp": held, "width": state.width, "bodies": tuple(state.contact_bodies)}
            self.log(f"holding the object, {state.width:.3f} m between the fingers")
            return Status.SUCCESS
        return self._failed("plan_failed", f"unknown phase {self.phase}")

    def _grip_for_weight(self) -> None:
        """Squeeze with the force the measured weight needs where that is more than the closing force."""
        force = float(self.read("force"))
        need = weighed_grip(self) if self.read("weigh_grip") else None
        if need is not None and need > force:
            self.robot.close_gripper(need)
            self.log(f"the object weighs more than {force:.0f} N holds: squeezing with {need:.1f} N")

    def _held_grasp(self) -> GraspCandidate:
        """The grasp as the hand closed it: the palm's pose then, the object's centre where it was planned.

        Flat pads squeeze without moving the object along the palm's z, and the coupled fingers centre
        it on the palm's y = 0: so its centre is the planned closing centre, seen from the palm.
        """
        g = self.executed
        details = dict(g.details)
        details["width_at_close"] = self.width_at_close
        details["pad_depth_at_close"] = pad_center_depth(self.width_at_close)
        return GraspCandidate(
            self.palm_at_close.copy(),
            self.width_at_close,
            g.score,
            self.palm_at_close[:3, 2].copy(),
            g.antipodal_quality,
            details,
        )

    # ---------------------------------------------------------------------------------- planning
    def _plan(self) -> Status:
        grasp = self.read("grasp")
        model = sense(self, world_model(self))
        est = model.target_estimate
        if (
            est is not None
            and model.target_in_view
            and np.linalg.norm(np.asarray(est)[:2] - grasp.center[:2]) > MOVED_DISTANCE
        ):
            return self._failed(
                "object_moved",
                f"the target is {np.linalg.norm(np.asarray(est)[:2] - grasp.center[:2]):.2f} m "
                "from where its grasp was planned",
            )
        if self.read("centre_on_pads"):
            grasp = centred_on_pads(grasp, self.read("support_height", None))
        motion = plan_grasp_motion(
            kinematics(self),
            whole_body_q(self.robot),
            self.robot.base_pose(),
            grasp,
            scene_checker(self.robot),
            self.rng,
            arm_seed=self.read("arm_seed", None),
            pregrasp_distance=self.read("pregrasp_distance"),
            base_motion=self.read("base_motion"),
            plan_time=self.read("plan_time"),
            veto_plan=lambda: planner_fails(self.services, "arm"),
        )
        if isinstance(motion, MotionFailure):
            return self._failed(motion.reason, motion.detail)
        self.approach_path = motion.approach
        self.executed = motion.grasp
        self.executor = TrajectoryExecutor(self.robot, motion.path)
        self.phase = "pregrasp"
        self.log(
            f"pre-grasp planned: {len(motion.path)} waypoints, {self.executor.duration:.1f} s; base moves "
            f"{motion.base_moved * 100:.1f} cm"
        )
        return Status.RUNNING

    def stop(self, new_status: Status) -> None:
        if self.executor is not None:
            self.executor.stop()


class StowArm(Skill):
    """Back the hand out along the palm's -z, then fold the arm for driving (collision-checked)."""

    stage = "grasp"
    ports = (
        InputPort("retreat", float, default=0.10, description="how far to back out first, m (0: not at all)"),
        InputPort("open", bool, default=True, description="open the gripper (drop what it holds) before backing out"),
    )
    budget_s = 30.0

    def start(self) -> None:
        self.phase = "open" if self.read("open") else "retreat"
        self.phase_t = self.now()
        self.executor: TrajectoryExecutor | None = None
        self.backed_off = False
        self.arm_trace: list[tuple[float, np.ndarray]] = []
        if self.read("open"):
            self.robot.open_gripper(hsrb_model.GRIPPER_MAX_OPENING)
            world_model(self).held_object = False

    def step(self) -> Status:
        robot = self.robot
        if self.phase == "open":
            if robot.gripper_state().moving and self.now() - self.phase_t < 3.0:
                return Status.RUNNING
            self.phase = "retreat"
        if self.phase == "retreat":
            kin = kinematics(self)
            q = whole_body_q(robot)
            path = None
            if self.read("retreat") > 0:
                path = cartesian_approach(
                    kin, q, -1.0, self.read("retreat"), steps=5, use_base=False, tol_pos=0.01, tol_rot=0.1
                )
                if path is None:  # straight up instead
                    q_up = dict(q)
                    q_up["arm_lift_joint"] = min(q["arm_lift_joint"] + self.read("retreat"), 0.69)
                    path = [q, q_up]
            self.executor = TrajectoryExecutor(self.robot, path or [q])
            self.phase = "retreating"
        if self.phase == "retreating":
            assert self.executor is not None
            if not self.executor.tick(self.now()):
                return Status.RUNNING
            kin = kinematics(self)
            q = whole_body_q(robot)
            goal = dict(q)
            goal.update(STOW_POSE)
            goal["arm_lift_joint"] = max(q["arm_lift_joint"], 0.0) if q["arm_flex_joint"] < -0.3 else 0.0
            path = None
            try:
                path = plan_joint_path(
                    kin, q, goal, ARM, scene_checker(robot), time_limit=0.5, seed=int(self.rng.integers(1 << 30))
                )
            except Exception as err:  # noqa: BLE001 - a checker problem must not keep the arm out
                self.log(f"stow planning raised {type(err).__name__}: {err}")
            if path is None:
                self.log("no collision-free stow path: folding directly")
                path = [q, goal]
            path.append({**goal, **STOW_POSE})
            self.executor = TrajectoryExecutor(self.robot, path)
            self.phase, self.phase_t = "folding", self.now()
            self.arm_trace = []
            return Status.RUNNING
        if self.phase == "folding":
            assert self.executor is not None
            if self.executor.tick(self.now()):
                return Status.SUCCESS
            if not self.backed_off and self._fold_stalled():
                self._back_off()
            return Status.RUNNING
        if self.phase == "backing":
            assert self.executor is not None
            if not self.executor.tick(self.now()) and self.now() - self.phase_t < 6.0:
                return Status.RUNNING
            self.executor.stop()
            # fold again from here: a new plan from where the arm now is
            self.executor = TrajectoryExecutor(self.robot, [whole_body_q(robot)])
            self.phase = "retreating"
            return Status.RUNNING
        return self.fail(f"unknown phase {self.phase}")

    def _fold_stalled(self) -> bool:
        """The fold is past its planned end and the arm has not moved for a while (it is blocked)."""
        assert self.executor is not None
        now = self.now()
        q = self.robot.joint_positions()
        self.arm_trace.append((now, np.array([q[n] for n in ARM if n in q])))
        self.arm_trace = [(t, a) for t, a in self.arm_trace if t >= now - STALL_WINDOW_S - 0.05]
        if now - self.phase_t < self.executor.duration + STALL_AFTER_S or self.arm_trace[0][0] > now - STALL_WINDOW_S:
            return False
        return bool(np.max(np.abs(self.arm_trace[-1][1] - self.arm_trace[0][1])) < STALL_RAD)

    def _back_off(self) -> None:
        """Hold the arm where it is stuck and move the base away (the hand under or against furniture)."""
        self.backed_off = True
        robot = self.robot
        model = world_model(self)
        blocked = model.grid.plan_blocked(hsrb_model.BASE_RADIUS + TIGHT_CLEARANCE, 0.0, False)
        pose = robot.base_pose()
        target = backoff_pose(pose, blocked, model.resolution, model.origin)
        if target is None:
            self.log("the arm cannot fold here and the base has no room to back off")
            return
        q = whole_body_q(robot)
        robot.command_joints({n: q[n] for n in ARM if n in q})
        self.log(f"the arm cannot fold here: backing the base off to ({target.x:.2f}, {target.y:.2f}) first")
        goal = {**q, "odom_x_joint": target.x, "odom_y_joint": target.y}
        self.executor = TrajectoryExecutor(robot, [q, goal])
        self.phase, self.phase_t = "backing", self.now()

    def stop(self, new_status: Status) -> None:
        if self.executor is not None:
            self.executor.stop()
