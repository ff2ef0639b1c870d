"""The honesty guard (issue 10, docs/robot.md "What the robot senses"): the simulator's ground truth fenced off.

A trial run with ``fence_ground_truth=True`` (:func:`capermoma_bt.experiments.trial.run_spec`) hands
the skills, instead of the simulated robot, the world and the session, three stand-ins that hold the
real objects privately and let through only what a real HSR measures:

- :class:`SensorOnlyRobot`: the :class:`~capermoma_bt.robot.interface.Robot` interface's methods
  (:data:`SENSED`: sensors, commands, the robot's own estimates and kinematic model) and the
  ``sensing`` set. Any other attribute (``ground_truth_base_pose``, ``ground_truth_link_pose``,
  ``localisation_error``, ``client``, ``body``, link and joint ids, contact events ...) is a read of
  ground truth. Camera frames come with their segmentation buffer and instance labels fenced (unless
  the trial's detector is the oracle, the one labelled ground-truth path); finger contact ids count
  as ground truth when a skill reads them non-empty.
- the world (``context.world``) and the clock (``context.clock``, the session: only ``now()``).

Every read is recorded in :class:`GroundTruthFence` ``.reads`` (with the stack frame that made it) and
raises :class:`GroundTruthRead`; a skill that catches the exception still leaves its record. The
judge, the observer and the metrics keep the real session: the fence object is the capability only
they hold. A test (tests/experiments/test_honesty_guard.py) runs whole trials with the fence and fails
on any record.
"""

from __future__ import annotations

import traceback
from collections.abc import Iterator, Mapping
from dataclasses import replace
from typing import Any

#: The robot's attributes a skill may use: the Robot interface (capermoma_bt.robot.interface) and
#: the realism steps in force. Everything a real HSR measures or commands, and its own estimates.
SENSED = frozenset(
    {
        "now",
        "base_pose",
        "base_velocity",
        "set_base_velocity",
        "stop_base",
        "move_base_to",
        "base_moving",
        "base_in_contact",
        "clear_base_contact",
        "joint_positions",
        "joint_velocities",
        "command_joints",
        "command_trajectory",
        "joints_moving",
        "open_gripper",
        "close_gripper",
        "gripper_state",
        "wrist_wrench",
        "reset_wrist_wrench",
        "camera_frame",
        "camera_intrinsics",
        "laser_scan",
        "link_pose",
        "urdf_path",
        "collision_checker",
        "sensing",
    }
)


class GroundTruthRead(RuntimeError):
    """A skill, plugin or planner read the simulator's ground truth through a fenced object."""


class GroundTruthFence:
    """The records of one trial's fence; the stand-ins report to it.

    Args:
        allow_segmentation: let camera frames keep their segmentation and labels (the oracle detector).
    """

    def __init__(self, *, allow_segmentation: bool = False) -> None:
        self.allow_segmentation = allow_segmentation
        #: one line per read: what was read, and the innermost project frame that read it
        self.reads: list[str] = []

    def violation(self, what: str) -> GroundTruthRead:
        """Record a read of ``what`` and return the exception to raise."""
        frames = [f for f in traceback.extract_stack()[:-2] if "honesty.py" not in f.filename]
        where = f"{frames[-1].filename}:{frames[-1].lineno} ({frames[-1].name})" if frames else "?"
        self.reads.append(f"{what} read at {where}")
        return GroundTruthRead(f"ground truth is fenced off from the skills: {what} (read at {where})")

    def install(self, context: Any) -> None:
        """Put the stand-ins into a skill context (after the faults: they wrap what the skills get)."""
        context.robot = SensorOnlyRobot(context.robot, self)
        context.world = Fenced("the simulated world (context.world)", self)
        context.clock = ClockOnly(context.clock, self)


class Fenced:
    """Stands where ground truth was: any use (attribute, item, iteration, array conversion) is a read."""

    __slots__ = ("_what", "_fence")

    def __init__(self, what: str, fence: GroundTruthFence) -> None:
        object.__setattr__(self, "_what", what)
        object.__setattr__(self, "_fence", fence)

    def _read(self, *_: Any, **__: Any) -> Any:
        raise object.__getattribute__(self, "_fence").violation(object.__getattribute__(self, "_what"))

    def __getattr__(self, name: str) -> Any:
        return self._read()

    __getitem__ = __iter__ = __len__ = __contains__ = __array__ = __call__ = _read
    __eq__ = __lt__ = __gt__ = __bool__ = __int__ = __float__ = _read  # type: ignore[assignment]
    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return f"<fenced: {object.__getattribute__(self, '_what')}>"


class FencedLabels(Mapping):
    """A frame's instance labels behind the fence: empty-looking to no one; any look is a read."""

    def __init__(self, fence: GroundTruthFence) -> None:
        self._fence = fence

    def __getitem__(self, key: Any) -> str:
        raise self._fence.violation("camera frame instance labels")

    def __iter__(self) -> Iterator[Any]:
        raise self._fence.violation("camera frame instance labels")

    def __len__(self) -> int:
        raise self._fence.violation("camera frame instance labels")


class ClockOnly:
    """The session as the skills' clock: ``now()`` only."""

    __slots__ = ("_now", "_fence")

    def __init__(self, clock: Any, fence: GroundTruthFence) -> None:
        object.__setattr__(self, "_now", clock.now)
        object.__setattr__(self, "_fence", fence)

    def now(self) -> float:
        return object.__getattribute__(self, "_now")()

    def __getattr__(self, name: str) -> Any:
        raise object.__getattribute__(self, "_fence").violation(f"the simulation session's {name!r}")


class SensorOnlyRobot:
    """The robot as the skills get it behind the fence: :data:`SENSED` only (see the module doc)."""

    __slots__ = ("_robot", "_fence")

    def __init__(self, robot: Any, fence: GroundTruthFence) -> None:
        object.__setattr__(self, "_robot", robot)
        object.__setattr__(self, "_fence", fence)

    def __getattr__(self, name: str) -> Any:
        fence: GroundTruthFence = object.__getattribute__(self, "_fence")
        robot = object.__getattribute__(self, "_robot")
        if name not in SENSED:
            if not hasattr(robot, name):  # not there at all: as the robot itself would answer
                raise AttributeError(f"{type(robot).__name__!r} object has no attribute {name!r}")
            raise fence.violation(f"robot.{name}")
        value = getattr(robot, name)
        if name == "camera_frame" and not fence.allow_segmentation:
            return lambda: _fenced_frame(robot.camera_frame(), fence)
        if name == "gripper_state":
            return lambda: _checked_grip(robot.gripper_state(), fence)
        return value

    def __setattr__(self, name: str, value: Any) -> None:
        raise object.__getattribute__(self, "_fence").violation(f"setting robot.{name}")


def _fenced_frame(frame: Any, fence: GroundTruthFence) -> Any:
    return replace(frame, segmentation=Fenced("camera frame segmentation", fence), instance_labels=FencedLabels(fence))


class _FencedContacts(tuple):
    """Contact ids the simulator found: reading them is a read of ground truth (empty: nothing to read)."""

    fence: GroundTruthFence

    def _read(self, *_: Any) -> Any:
        raise self.fence.violation("gripper contact ids")

    __getitem__ = __iter__ = __contains__ = _read  # type: ignore[assignment]

    def __bool__(self) -> bool:
        raise self.fence.violation("gripper contact ids")


def _checked_grip(state: Any, fence: GroundTruthFence) -> Any:
    if not state.contact_bodies and not state.both_fingers_in_contact:
        return state  # the hand's own readings only (grasp_sensing)
    contacts = _FencedContacts(state.contact_bodies)
    contacts.fence = fence
    return replace(state, contact_bodies=contacts, both_fingers_in_contact=Fenced("gripper finger contacts", fence))
