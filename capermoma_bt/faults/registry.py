"""The named faults: what each one is, where it acts, its parameters and their defaults.

A fault type is a :class:`FaultType`: a name, a one-line description, the boundary it acts at
(where a real fault of its kind would arise), what the robot can sense of it, and its parameters
(:class:`Param`, each with a default, a range and a help line). :data:`FAULTS` holds every fault
type, in the order ``capermoma bench faults`` runs them; :mod:`capermoma_bt.faults.spec` parses
the ``--faults`` syntax against it and :mod:`capermoma_bt.faults.inject` builds the faults.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Param:
    """One parameter of a fault.

    Attributes:
        name: the key in the ``--faults`` syntax (``p`` in ``detector_miss:p=0.3``).
        default: its value when the spec leaves it out; its type (float, int or str) is the parameter's.
        help: one line: what it means, with its unit.
        low, high: the closed range a number must lie in (``None``: unbounded on that side).
    """

    name: str
    default: float | int | str
    help: str
    low: float | None = None
    high: float | None = None

    @property
    def kind(self) -> type:
        return type(self.default)

    def convert(self, text: str) -> float | int | str:
        """The value of ``text`` for this parameter.

        Raises:
            ValueError: not a value of the parameter's type, or out of its range (the message says which).
        """
        if self.kind is str:
            if not text or not all(c.isalnum() or c in "_-." for c in text):
                raise ValueError(f"must be a name (letters, digits, '_', '-', '.'), not {text!r}")
            return text
        try:
            value: float | int = int(text) if self.kind is int else float(text)
        except ValueError:
            raise ValueError(f"must be {'an integer' if self.kind is int else 'a number'}, not {text!r}") from None
        if value != value or value in (float("inf"), float("-inf")):
            raise ValueError(f"must be a finite number, not {text!r}")
        if (self.low is not None and value < self.low) or (self.high is not None and value > self.high):
            raise ValueError(f"must be in [{_bound(self.low)}, {_bound(self.high)}], not {text}")
        return value

    def range_text(self) -> str:
        if self.kind is str:
            return "a name"
        if self.low is None and self.high is None:
            return "any"
        return f"[{_bound(self.low)}, {_bound(self.high)}]"


def _bound(value: float | None) -> str:
    return "inf" if value is None else f"{value:g}"


@dataclass(frozen=True)
class FaultType:
    """A kind of fault the trial can inject.

    Attributes:
        name: its name in ``--faults`` (``detector_miss``).
        description: one line: what goes wrong.
        boundary: where it acts (the interface it wraps or the simulator part it changes).
        sensed: what the robot can sense of it (it is never told that a fault is active).
        params: its parameters, with defaults.
    """

    name: str
    description: str
    boundary: str
    sensed: str
    params: tuple[Param, ...] = ()

    def param(self, name: str) -> Param | None:
        return next((p for p in self.params if p.name == name), None)

    def defaults(self) -> dict[str, Any]:
        return {p.name: p.default for p in self.params}


FAULTS: Mapping[str, FaultType] = {
    f.name: f
    for f in (
        FaultType(
            "detector_miss",
            "the detector misses objects: each detection is dropped with probability p",
            boundary="detector output (wraps whichever detector plugin the trial uses)",
            sensed="fewer detections: frames in which the target is in view but not reported",
            params=(Param("p", 0.3, "probability that a detection is dropped, per detection and frame", 0.0, 1.0),),
        ),
        FaultType(
            "detector_false_positive",
            "the detector reports things that are not there: with probability p a frame gets one extra "
            "detection of the target's label, a random box anywhere in the image",
            boundary="detector output (wraps whichever detector plugin the trial uses)",
            sensed="detections of the target's label at places where it is not (on walls, floor, other objects)",
            params=(
                Param("p", 0.2, "probability that a frame gets a false detection", 0.0, 1.0),
                Param("size", 0.12, "the false box's largest side as a fraction of the image width", 0.01, 1.0),
            ),
        ),
        FaultType(
            "depth_noise",
            "the depth camera is noisier: the axial noise is `scale` times the sensor model's, with "
            "more pixels dropped",
            boundary="camera output (the depth image of every frame)",
            sensed="noisier depth and more invalid (NaN) pixels",
            params=(
                Param("scale", 3.0, "factor on the depth noise's standard deviation (1: the sensor model)", 1.0, 20.0),
                Param(
                    "dropout", 0.02, "extra fraction of depth pixels dropped (NaN), on top of the model's 1 %", 0.0, 1.0
                ),
            ),
        ),
        FaultType(
            "frame_drop",
            "camera frames are lost: each new frame is dropped with probability p (the last delivered "
            "one stays the current frame)",
            boundary="camera output (the frame stream)",
            sensed="the frame's stamp stops advancing for a while",
            params=(Param("p", 0.3, "probability that a new frame is dropped", 0.0, 0.95),),
        ),
        FaultType(
            "frame_delay",
            "camera frames arrive late: each frame is delivered `delay` simulated seconds after it "
            "was taken (with the pose it was taken from)",
            boundary="camera output (the frame stream)",
            sensed="frame stamps lag the clock by the delay; the image shows where things were",
            params=(
                Param("delay", 0.5, "latency of every frame, simulated seconds (0.5 s: 5 ticks at 10 Hz)", 0.0, 5.0),
            ),
        ),
        FaultType(
            "grip_friction",
            "the grasp slips: the finger pads' friction is lowered to `factor` times its value "
            "(a wet or greasy object)",
            boundary="simulator contact model (the finger pads' friction coefficients)",
            sensed="the object slides or drops between the fingers (the gripper's width and contacts)",
            params=(Param("factor", 0.15, "factor on the pads' lateral and spinning friction", 0.0, 1.0),),
        ),
        FaultType(
            "target_nudge",
            "the target is pushed a few cm once, at a seeded moment while the base drives toward it",
            boundary="simulator world (the target's pose, moved on its table)",
            sensed="the target appears somewhere else in the camera images from then on",
            params=(
                Param("dist", 0.05, "how far the target is moved, m", 0.0, 0.3),
                Param(
                    "near", 0.6, "the push happens while the base is farther than this from the target, m", 0.0, 10.0
                ),
                Param("far", 2.0, "... and nearer than a seeded distance in [near, far], m", 0.0, 20.0),
            ),
        ),
        FaultType(
            "wheel_slip",
            "the wheels slip: each base velocity command is achieved only in part (a seeded fraction "
            "in [1 - 2 loss, 1], mean 1 - loss, drawn for x-y and rotation apart)",
            boundary="base actuation (the velocity commands the base carries out)",
            sensed="the base pose (localisation) advances less than commanded",
            params=(Param("loss", 0.3, "mean fraction of the commanded motion that is lost", 0.0, 0.5),),
        ),
        FaultType(
            "planner_fail",
            "the arm's motion planner fails: its first `calls` calls return no path",
            boundary="planner call (GraspObject's OMPL path to the pre-grasp configuration)",
            sensed="the planner reports no path (plan_failed)",
            params=(Param("calls", 1, "how many of the first calls fail", 0, 100),),
        ),
        FaultType(
            "skill_raise",
            "a skill raises: the tick of node `node` raises an exception once (a bug, a driver error)",
            boundary="skill tick (the node's step())",
            sensed="the node fails with the exception as its reason",
            params=(
                Param("node", "GraspObject", "the node's name in the tree (or its type ID)"),
                Param(
                    "tick",
                    0,
                    "which of the node's ticks raises, counted from 1 (0: a seeded one of the first 10)",
                    0,
                    100000,
                ),
            ),
        ),
    )
}
