"""Explore: search an unknown room for the target (thesis §4.2.1-4.2.3)."""

from __future__ import annotations

import numpy as np

from capermoma_bt.framework.skill import InputPort, Skill, Status
from capermoma_bt.mapping.nbv import next_best_view
from capermoma_bt.perception.entropy import EntropyHeadPolicy, to_gray
from capermoma_bt.planning.execution import BaseDriver
from capermoma_bt.planning.navigator import Navigator, NavStatus
from capermoma_bt.skilllib import drive, sense, world_model
from capermoma_bt.skilllib.ports import CONFIRMATIONS, TARGET_POINT


class Explore(Skill):
    """Search for the target: next-best-view base goals, entropy-driven head, detection every frame."""

    stage = "exploration"

    ports = (
        InputPort(
            "target_label", str, default="", description="label of the object to find (default: the run's target)"
        ),
        InputPort("min_score", float, default=0.3, description="lowest detection score that counts"),
        CONFIRMATIONS.input(default=3),
        InputPort("path_cost_weight", float, default=0.25, description="lambda of gain * exp(-lambda * cost), 1/m"),
        InputPort("entropy_head", bool, default=True, description="turn the head toward the highest-entropy cell"),
        TARGET_POINT.output("the first estimate"),
    )
    budget_s = 600.0

    def setup(self, context) -> None:
        # the perception stack starts with the run, as on a real robot: not inside a stage's time
        world_model(self, self.read("target_label") or None)

    def utility(self) -> float:
        """Worth exploring as long as the target is not found: 1 - the world model's confidence."""
        return 1.0 - world_model(self).confidence(self.read("confirmations"))

    def start(self) -> None:
        self.model = world_model(self, self.read("target_label") or None)
        self.policy = EntropyHeadPolicy()
        self.driver: BaseDriver | None = None
        self.goal = None
        self.failed_goals = 0

    def step(self) -> Status:
        model = sense(self, self.model)
        k, min_score = self.read("confirmations"), self.read("min_score")
        if model.tracker.confirmed(k, min_score):
            model.tracker.lock()
            self.robot.stop_base()
            point = model.target_estimate
            self.write("target_point", np.asarray(point, float))
            self.log(f"target '{model.target_label}' found at {np.round(point, 3).tolist()}")
            return Status.SUCCESS
        if self.read("entropy_head") and model.frame is not None:
            q = self.robot.joint_positions()
            pan, tilt = self.policy.next_target(to_gray(model.frame.rgb), q["head_pan_joint"], q["head_tilt_joint"])
            self.robot.command_joints({"head_pan_joint": pan, "head_tilt_joint": tilt})
        if model.target_in_view:
            # something that may be the target is in view: stand still and let it confirm
            self.robot.stop_base()
            return Status.RUNNING
        if self.driver is None:
            diag: dict = {}
            nbv = next_best_view(
                model.grid,
                self.robot.base_pose(),
                self.rng,
                lam=self.read("path_cost_weight"),
                unseen=model.search_unseen(),
                sensor_range=model.search_range,
                robot_radius=model.robot_radius,
                inflation=0.02,
                diagnostics=diag,
            )
            if nbv is None:
                self.robot.stop_base()
                return self.fail(f"no_frontier: the target was not found ({diag.get('reason', 'map complete')})")
            self.goal = nbv.goal
            self.driver = BaseDriver(self.robot, Navigator(nbv.goal, seed=int(self.rng.integers(1 << 30))))
        step = drive(self, self.driver, model)
        if step.status is NavStatus.ARRIVED:
            self.driver = None
        elif step.status is NavStatus.FAILED:
            self.failed_goals += 1
            self.log(f"exploration goal unreachable ({step.reason}); choosing another")
            self.driver = None
            if self.failed_goals > 25:
                return self.fail(f"no_frontier: {self.failed_goals} exploration goals failed ({step.reason})")
        return Status.RUNNING

    def stop(self, new_status: Status) -> None:
        self.robot.stop_base()
