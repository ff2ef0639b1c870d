"""Ports that several skills share, declared once, so that a port means the same in every skill.

A :class:`SharedPort` is one blackboard quantity: its port name, its type and what it means (frame,
units, what made it). A skill declares it with :meth:`SharedPort.input`, :meth:`SharedPort.output`
or :meth:`SharedPort.inout`, adding only its own part (``role``: where the value comes from, what a
missing one means), which the description shows after the meaning::

    from capermoma_bt.skilllib.ports import FINAL_POSE, GOAL

    class DriveTo(Skill):
        ports = (GOAL.input(), OutputPort("speed", float), FINAL_POSE.output())

Two skills that pass a value through the blackboard thus agree on its name, type and meaning: the
one that writes ``grasps`` and the one that reads it declare the same :data:`GRASPS`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from capermoma_bt.framework.catalog import PortSpec
from capermoma_bt.framework.ports import InOutPort, InputPort, OutputPort
from capermoma_bt.robot.interface import Pose2D


@dataclass(frozen=True)
class SharedPort:
    """A port several skills declare: its name, type and meaning.

    Attributes:
        name: the port's name in tree files.
        type: the value's type (``object``: only through the blackboard).
        meaning: what the value is, the first part of every declaration's description.
    """

    name: str
    type: Any
    meaning: str

    def _description(self, role: str) -> str:
        return f"{self.meaning}; {role}" if role else self.meaning

    def input(self, role: str = "", *, required: bool = True, default: Any = None) -> PortSpec:
        """The skill reads it.

        Args:
            role: what this skill adds to the meaning (its source, what a missing value means).
            required: whether the tree file must set it (False: the skill copes without it).
            default: the value when the tree file does not set it (then it is not required).
        """
        return InputPort(
            self.name,
            self.type,
            default=default,
            description=self._description(role),
            required=required and default is None,
        )

    def output(self, role: str = "") -> PortSpec:
        """The skill writes it (``role``: what this skill's value is, beyond the meaning)."""
        return OutputPort(self.name, self.type, description=self._description(role))

    def inout(self, role: str = "", *, required: bool = False) -> PortSpec:
        """The skill reads and writes it (``role`` as for :meth:`input`)."""
        return InOutPort(self.name, self.type, description=self._description(role), required=required)


# --- the target, as perception finds and maps it ---
TARGET_POINT = SharedPort("target_point", object, "the target's 3-D point (map frame, metres)")
TARGET_CLOUD = SharedPort("target_cloud", object, "(points (N,3), normals (N,3)) of the target, map frame")
SCENE_CLOUD = SharedPort("scene_cloud", object, "(points, normals) around the target, map frame, for collision checks")
SUPPORT_HEIGHT = SharedPort("support_height", float, "height of the surface the target stands on (m)")
CONFIRMATIONS = SharedPort("confirmations", int, "consecutive frames the target must be seen on")

# --- grasps: synthesis, the base placement for one, recovery from a failed one ---
GRASPS = SharedPort("grasps", object, "list of GraspCandidate, best first")
GRASP = SharedPort("grasp", object, "a GraspCandidate (map frame)")
GRASP_INDEX = SharedPort("grasp_index", int, "index of a grasp in the grasps list")
BASE_GOAL = SharedPort("base_goal", Pose2D, "where the base stands for a grasp (map frame)")
ARM_SEED = SharedPort("arm_seed", object, "arm joints to start the grasp's IK from")
FAILURES = SharedPort("failures", object, "the list of failed grasp attempts (NoteGraspFailure)")
FAILURE = SharedPort("failure", str, "a failure's cause, one word ('' on success)")
HELD_BODY = SharedPort("held_body", object, "what the fingers hold (the collision checker carries it)")

# --- the base ---
GOAL = SharedPort("goal", Pose2D, "the base pose to reach (map frame)")
FINAL_POSE = SharedPort("final_pose", Pose2D, "where the base stopped")
FACE_TARGET = SharedPort("face_target", bool, "keep the base turned to the tracked target while driving")
