"""A stub test plugin of Nav2's node names, on the stand-in robot (not a module of tests).

Nav2's behaviour trees name their own control nodes, decorators, actions and conditions; this
plugin provides them with Nav2's semantics where the tree's logic depends on them (PipelineSequence,
GoalUpdated, the recovery conditions) and with a small stand-in behaviour where Nav2 would call a ROS
server (a straight-line "planner", a go-to-point "controller", spins and back-ups on the base). It is
registered through the ``capermoma_register_nodes`` hook, as a plugin that builds its node set in code.
RoundRobin and RateController come from the example plugin distribution (capermoma-bt-example-controls),
RecoveryNode and ReactiveFallback are built in.
"""

from __future__ import annotations

import math
from collections.abc import Sequence as SequenceT
from typing import Any

from py_trees.behaviour import Behaviour

from capermoma_bt.framework.hookspecs import hookimpl
from capermoma_bt.framework.nodetype import ChildTicks, Control, Leaf, Status
from capermoma_bt.framework.skill import InputPort, OutputPort, Skill

#: Nav2's error codes the recovery conditions test for (nav2_msgs action results); 0 is "none".
FOLLOW_PATH_FAILED = 106  # FollowPath: FAILED_TO_MAKE_PROGRESS
NO_VALID_PATH = 204  # ComputePathToPose: NO_VALID_PATH


class PipelineSequence(Control):
    """Nav2: tick children from the first every tick, as far as the furthest one reached; a FAILURE fails all, SUCCESS when the last succeeds."""

    def __init__(self, name: str, children: SequenceT[Behaviour] | None = None) -> None:
        super().__init__(name, children)
        self.reached = 0

    def initialise(self) -> None:
        self.reached = 0

    def decide(self) -> ChildTicks:
        for i, child in enumerate(self.children):
            status = yield from self.tick_child(child)
            if status == Status.FAILURE:
                self.reached = 0
                return Status.FAILURE
            if status == Status.RUNNING and i >= self.reached:
                self.reached = i
                return Status.RUNNING
        self.reached = 0
        return Status.SUCCESS


class GoalUpdated(Leaf):
    """Nav2: SUCCESS when the root blackboard's goal was written since the last tick, else FAILURE."""

    kind = "Condition"

    def __init__(self, name: str) -> None:
        super().__init__(name)
        self.seen: int | None = None

    def update(self) -> Status:
        version = self.bound.blackboard.version("/goal")
        if self.seen is None:
            self.seen = version
            return Status.FAILURE
        updated = version != self.seen
        self.seen = version
        return Status.SUCCESS if updated else Status.FAILURE


class _Selector(Skill):
    ports = (InputPort("topic_name", str, default="", description="where Nav2 listens for a new choice"),)
    choice = ""

    def step(self) -> Status:
        self.write(f"selected_{self.choice}", self.read(f"default_{self.choice}"))
        return Status.SUCCESS


class GlobalUpdatedGoal(GoalUpdated):
    """Nav2: SUCCESS when the goal was written since the last tick (the navigator's global view)."""


class _NamedSelector(_Selector):
    def step(self) -> Status:
        self.write(f"selected_{self.choice}", self.read(f"default_{self.choice}"))
        return Status.SUCCESS


def _selector(choice: str, default: str) -> type[Skill]:
    ports = _Selector.ports + (
        InputPort(f"default_{choice}", str, default=default, description="the default"),
        OutputPort(f"selected_{choice}", str, description=f"the {choice} to use"),
    )
    name = "".join(part.title() for part in choice.split("_")) + "Selector"
    return type(
        name,
        (_NamedSelector,),
        {
            "__doc__": f"Write the {choice} to use (here: always the default).",
            "choice": choice,
            "ports": ports,
            "__module__": __name__,
        },
    )


ProgressCheckerSelector = _selector("progress_checker", "progress_checker")
GoalCheckerSelector = _selector("goal_checker", "goal_checker")
PathHandlerSelector = _selector("path_handler", "PathHandler")


class IsGoalNearby(Skill):
    """SUCCESS when the base is within proximity_threshold metres of the end of path."""

    kind = "Condition"
    ports = (
        InputPort("path", object, description="the current path"),
        InputPort("proximity_threshold", float, default=3.0, description="metres"),
        InputPort("max_robot_pose_search_dist", float, default=-1.0, description="unused here"),
    )

    def step(self) -> Status:
        x, y, _ = self.read("path")[-1]
        pose = self.robot.base_pose()
        near = math.hypot(x - pose.x, y - pose.y) <= self.read("proximity_threshold")
        return Status.SUCCESS if near else Status.FAILURE


class TruncatePathLocal(Skill):
    """The part of input_path still ahead (here: all of it)."""

    ports = (
        InputPort("input_path", object, description="a path"),
        OutputPort("output_path", object, description="the part kept"),
        InputPort("distance_forward", float, default=8.0, description="metres"),
        InputPort("distance_backward", float, default=4.0, description="metres"),
    )

    def step(self) -> Status:
        self.write("output_path", list(self.read("input_path")))
        return Status.SUCCESS


class ValidatePath(Skill):
    """SUCCESS when path has at least two poses."""

    kind = "Condition"
    ports = (InputPort("path", object, description="a path"),)

    def step(self) -> Status:
        return Status.SUCCESS if len(self.read("path")) >= 2 else Status.FAILURE


class ControllerSelector(_Selector):
    """Write the controller to use (here: always the default)."""

    choice = "controller"
    ports = _Selector.ports + (
        InputPort("default_controller", str, default="FollowPath", description="the default"),
        OutputPort("selected_controller", str, description="the controller to use"),
    )


class PlannerSelector(_Selector):
    """Write the planner to use (here: always the default)."""

    choice = "planner"
    ports = _Selector.ports + (
        InputPort("default_planner", str, default="GridBased", description="the default"),
        OutputPort("selected_planner", str, description="the planner to use"),
    )


_ERROR_PORTS = (
    OutputPort("error_code_id", int, description="0, or Nav2's error code of the failure"),
    OutputPort("error_msg", str, description="why it failed"),
)


class ComputePathToPose(Skill):
    """A straight-line path from the base to goal (x;y;theta)."""

    ports = (
        InputPort("goal", list[float], description="x;y;theta in the map frame"),
        InputPort("start", list[float], required=False, description="x;y;theta (default: the base)"),
        InputPort("planner_id", str, default="", description="which planner"),
        OutputPort("path", object, description="the path, a list of (x, y, theta)"),
    ) + _ERROR_PORTS

    def step(self) -> Status:
        goal = [float(v) for v in self.read("goal")]
        if len(goal) < 2:
            self.write("error_code_id", NO_VALID_PATH)
            return self.fail("goal needs x;y[;theta]")
        pose = self.robot.base_pose()
        start = self.read("start") if self.is_set("start") else [pose.x, pose.y, pose.theta]
        self.write("path", [tuple(start), (goal[0], goal[1], goal[2] if len(goal) > 2 else 0.0)])
        self.write("error_code_id", 0)
        return Status.SUCCESS


class FollowPath(Skill):
    """Drive the base to the end of path; fails its first fail_times runs (to exercise recoveries)."""

    ports = (
        InputPort("path", object, description="from ComputePathToPose"),
        InputPort("controller_id", str, default="", description="which controller"),
        InputPort("goal_checker_id", str, default="", description="which goal checker"),
        InputPort("progress_checker_id", str, default="", description="which progress checker"),
        InputPort("fail_times", int, default=0, description="stub only: runs that fail first"),
        OutputPort("tracking_feedback", object, description="progress along the path"),
    ) + _ERROR_PORTS

    def setup(self, context: Any) -> None:
        self.runs = 0

    def start(self) -> None:
        self.runs += 1

    def step(self) -> Status:
        if self.runs <= self.read("fail_times"):
            self.write("error_code_id", FOLLOW_PATH_FAILED)
            return self.fail("stub: no progress")
        x, y, _ = self.read("path")[-1]
        pose = self.robot.base_pose()
        dx, dy = x - pose.x, y - pose.y
        if math.hypot(dx, dy) < 0.03:
            self.robot.stop_base()
            self.write("error_code_id", 0)
            return Status.SUCCESS
        c, s = math.cos(pose.theta), math.sin(pose.theta)
        self.robot.set_base_velocity(1.5 * (c * dx + s * dy), 1.5 * (-s * dx + c * dy), 0.0)
        return Status.RUNNING

    def stop(self, new_status: Status) -> None:
        self.robot.stop_base()


class _RecoveryHelps(Skill):
    kind = "Condition"
    ports = (InputPort("error_code", int, default=0, description="the error code of the failed action"),)
    helps: tuple[int, ...] = ()

    def step(self) -> Status:
        return Status.SUCCESS if int(self.read("error_code")) in self.helps else Status.FAILURE


class WouldAControllerRecoveryHelp(_RecoveryHelps):
    """SUCCESS when the controller's error is one a recovery can help with."""

    helps = (FOLLOW_PATH_FAILED,)


class WouldAPlannerRecoveryHelp(_RecoveryHelps):
    """SUCCESS when the planner's error is one a recovery can help with."""

    helps = (NO_VALID_PATH,)


class ClearEntireCostmap(Skill):
    """Clear a costmap (here: nothing to clear)."""

    ports = (
        InputPort("service_name", str, default="", description="the costmap's clearing service"),
        InputPort("server_timeout", float, default=1.0, description="seconds"),
    )

    def step(self) -> Status:
        return Status.SUCCESS


class _Timed(Skill):
    duration_port = ""

    def start(self) -> None:
        self.until = self.now() + self.duration()

    def duration(self) -> float:
        return float(self.read(self.duration_port))

    def step(self) -> Status:
        if self.now() >= self.until - 1e-9:
            self.robot.stop_base()
            self.write("error_code_id", 0)
            return Status.SUCCESS
        self.move()
        return Status.RUNNING

    def move(self) -> None:
        """Command the base for one tick."""

    def stop(self, new_status: Status) -> None:
        self.robot.stop_base()


class Spin(_Timed):
    """Turn the base in place by spin_dist radians."""

    ports = (
        InputPort("spin_dist", float, default=1.57, description="radians"),
        InputPort("time_allowance", float, default=10.0, description="seconds"),
        InputPort("is_recovery", bool, default=True, description="counted as a recovery"),
    ) + _ERROR_PORTS

    def duration(self) -> float:
        return abs(self.read("spin_dist")) / 1.0

    def move(self) -> None:
        self.robot.set_base_velocity(0.0, 0.0, math.copysign(1.0, self.read("spin_dist")))


class Wait(_Timed):
    """Wait wait_duration seconds of sim time."""

    duration_port = "wait_duration"
    ports = (InputPort("wait_duration", float, default=1.0, description="seconds"),) + _ERROR_PORTS


class BackUp(_Timed):
    """Drive backwards backup_dist metres at backup_speed."""

    ports = (
        InputPort("backup_dist", float, default=0.15, description="metres"),
        InputPort("backup_speed", float, default=0.025, description="metres per second"),
        InputPort("time_allowance", float, default=10.0, description="seconds"),
    ) + _ERROR_PORTS

    def duration(self) -> float:
        return abs(self.read("backup_dist")) / max(abs(self.read("backup_speed")), 1e-6)

    def move(self) -> None:
        self.robot.set_base_velocity(-abs(self.read("backup_speed")), 0.0, 0.0)


NODES = {
    cls.__name__: cls
    for cls in (
        PipelineSequence,
        GoalUpdated,
        GlobalUpdatedGoal,
        ControllerSelector,
        PlannerSelector,
        ProgressCheckerSelector,
        GoalCheckerSelector,
        PathHandlerSelector,
        IsGoalNearby,
        TruncatePathLocal,
        ValidatePath,
        ComputePathToPose,
        FollowPath,
        WouldAControllerRecoveryHelp,
        WouldAPlannerRecoveryHelp,
        ClearEntireCostmap,
        Spin,
        Wait,
        BackUp,
    )
}


@hookimpl
def capermoma_register_nodes(registry: Any) -> None:
    for name, cls in NODES.items():
        registry.add(name, cls)
