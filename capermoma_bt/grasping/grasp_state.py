"""Held, missed or slipped, from what the HSR measures (the ``grasp_sensing`` realism step).

The real robot does not know which body its fingers touch. It knows the hand motor's angle (the
width between the fingers), the motor's effort, and the wrist force/torque sensor. So:

* **after closing** (:func:`after_closing`): the fingers stopped short of meeting
  (``width > EMPTY_WIDTH``) and the motor is pushing (``effort >= STALL_FRACTION x`` the torque limit
  the close command set: stalled against something). Fingers that met each other, or that stopped
  without squeezing, hold nothing: *missed*.
* **on lift** (:func:`after_lift`): the object's weight appears on the wrist sensor (the upward force
  in the map frame, with the sensor zeroed before the grasp with the hand empty). No weight (below
  :data:`MIN_WEIGHT_N`) or fingers that closed: *slipped*.
* **while carrying** (:class:`HoldMonitor`): the fingers stay apart, and while the arm stands still
  the weight stays: a load below ``SLIP_FRACTION`` of the weight seen on lift for
  :data:`SLIP_PERSIST_S`, or fingers that closed: *slipped*. While the arm moves, the hand's own
  inertia (0.55 kg, accelerated by up to ~2 m/s^2 in a fold) moves the reading by about the apple's
  weight, so only the width counts then.
* **creep** (:meth:`HoldMonitor.creep`): an object held off its widest section (the pads on its
  curved side below the equator, or on an edge) is pushed out by the squeeze: the fingers close in
  on it millimetre by millimetre while the weight stays on the wrist until it falls. The width lost
  since the lift (more than :data:`CREEP_M`) is that slip, seen before the drop.
* **grip from the weight** (:func:`grip_force_for_weight`): the squeeze the two pads need to hold
  the weight measured on lift on friction alone, with the carry's accelerations and a margin.

What is held is "the target that was grasped": no body id. Pure: readings in, a verdict out.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

#: Fingertip separation at or below which the fingers met each other: nothing between them (m).
EMPTY_WIDTH = 0.008
#: The motor pushes against something when its effort is at least this share of its torque limit.
STALL_FRACTION = 0.5
#: The least weight (N) that counts as "something was lifted": ~30 g, well above the filtered noise.
MIN_WEIGHT_N = 0.3
#: While carrying, a load below this share of the lifted weight means the object left the hand ...
SLIP_FRACTION = 0.5
#: ... once it lasted this long (s of sim time).
SLIP_PERSIST_S = 0.3
#: Fingers that closed in by more than this since the lift (m) while carrying: the object is
#: creeping out of the pads (a sphere held off its equator, squeezed out along the pads).
CREEP_M = 0.003

#: Friction coefficient assumed between the pads and an unknown object (rubber on fruit, card,
#: painted metal, plastic: 0.5-1.0); the low end, a modelling assumption.
GRIP_FRICTION = 0.5
#: Acceleration (m/s^2) the held object must follow besides gravity: the carrying base's 1.0 and
#: the arm's legs (planning.execution.CARRY_ACC_XY, the arm's acceleration limits), rounded up.
GRIP_ACCEL = 2.0
#: Margin on the squeeze that friction needs (a grasp off the object's centre of mass twists it).
GRIP_SAFETY = 2.0
#: The squeeze's range (N): below the least the motor holds steadily, above the gripper's limit
#: (capermoma_bt.sim.robot.SimRobot.close_gripper clips at 40 N; the HSR's hand, about the same).
GRIP_MIN_N, GRIP_MAX_N = 5.0, 40.0


class GraspVerdict(str, Enum):
    """What the readings say about the hand."""

    HELD = "held"
    MISSED = "missed"
    SLIPPED = "slipped"


def after_closing(width: float, effort: float, effort_limit: float) -> GraspVerdict:
    """HELD when the closed fingers stopped apart and the motor pushes against what is between them.

    Args:
        width: fingertip separation after the fingers stopped (m).
        effort: the hand motor's torque now (N m, magnitude).
        effort_limit: the torque limit of the close command (N m).
    """
    pushing = effort_limit > 0.0 and effort >= STALL_FRACTION * effort_limit
    return GraspVerdict.HELD if width > EMPTY_WIDTH and pushing else GraspVerdict.MISSED


def after_lift(width: float, load: float) -> GraspVerdict:
    """HELD when the fingers are still apart and the lift put weight on the wrist.

    Args:
        width: fingertip separation now (m).
        load: the wrist's upward force in the map frame (N), the sensor zeroed with the hand empty.
    """
    return GraspVerdict.HELD if width > EMPTY_WIDTH and load >= MIN_WEIGHT_N else GraspVerdict.SLIPPED


def grip_force_for_weight(weight: float, *, gravity: float = 9.81) -> float:
    """The squeeze (N per pad) that holds an object of measured ``weight`` (N) on the pads' friction.

    Two pads each pressing with ``F`` hold by friction ``2 mu F``; the object pulls with its weight
    and its inertia, ``W (1 + a / g)``; with the margin ``S``: ``F = S W (1 + a / g) / (2 mu)``,
    within [:data:`GRIP_MIN_N`, :data:`GRIP_MAX_N`]. A 150 g apple needs the least, 5 N; the 1.1 kg
    bleach bottle about 27 N.
    """
    need = GRIP_SAFETY * max(float(weight), 0.0) * (1.0 + GRIP_ACCEL / gravity) / (2.0 * GRIP_FRICTION)
    return min(max(need, GRIP_MIN_N), GRIP_MAX_N)


@dataclass
class HoldMonitor:
    """Watches the weight that appeared on lift while the object is carried.

    Attributes:
        weight: the wrist's upward force (N) right after the lift.
        low_since: sim time since when the load has been too low (``None``: it is not).
        width: the width between the fingers right after the lift (m; ``None``: not known).
        reported: the largest creep (m) reported so far (:func:`capermoma_bt.skilllib.creep_report`).
    """

    weight: float
    low_since: float | None = None
    width: float | None = None
    reported: float = 0.0

    def creep(self, width: float) -> float:
        """How far (m) the fingers closed in since the lift (0 when the width at lift is not known)."""
        return 0.0 if self.width is None else max(self.width - float(width), 0.0)

    def creeping(self, width: float) -> bool:
        """Whether the object is creeping out of the pads: the fingers closed in by more than :data:`CREEP_M`."""
        return self.creep(width) > CREEP_M

    def update(self, stamp: float, width: float, load: float, arm_still: bool = True) -> GraspVerdict:
        """The verdict at sim time ``stamp`` from the width (m) and the wrist's upward force (N).

        ``arm_still``: whether the arm stands still (else the load is not judged, only the width).
        """
        if width <= EMPTY_WIDTH:
            return GraspVerdict.SLIPPED
        if not arm_still or load >= SLIP_FRACTION * self.weight:
            self.low_since = None
            return GraspVerdict.HELD
        if self.low_since is None:
            self.low_since = stamp
        return GraspVerdict.SLIPPED if stamp - self.low_since >= SLIP_PERSIST_S else GraspVerdict.HELD

    def released(self, load: float) -> bool:
        """Whether the weight has left the wrist (after opening the hand to let the object go)."""
        return load < SLIP_FRACTION * self.weight
