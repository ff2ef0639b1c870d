"""Simulated time: the only clock a skill sees.

A :class:`SimClock` is the clock when no simulator provides time (unit tests, trees without a
robot). A :class:`Simulation` is what the runner advances between ticks: the stand-in robot
(:mod:`capermoma_bt.robot.standin`) and the PyBullet session both are one.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable


@runtime_checkable
class Clock(Protocol):
    """What tells the time: sim time, the only clock a skill sees (a robot, a session, a SimClock)."""

    def now(self) -> float:
        """Sim time, seconds."""


@runtime_checkable
class Simulation(Protocol):
    """What the runner drives: it reads the time and advances the world between ticks."""

    def now(self) -> float:
        """Sim time, seconds."""

    def step(self, dt: float) -> object:
        """Advance physics / kinematics by ``dt`` seconds of sim time (what it returns is ignored)."""


class SimClock:
    """A clock that moves only when told to: ``advance(dt)``.

    Time is kept as a sum of the steps; :meth:`now` is exact for the runner's fixed tick period
    up to float rounding, which is why time comparisons in the framework use a small tolerance
    (:data:`TIME_EPS`).
    """

    def __init__(self, start: float = 0.0) -> None:
        self._now = float(start)

    def now(self) -> float:
        return self._now

    def advance(self, dt: float) -> None:
        if dt < 0:
            raise ValueError(f"time cannot go backwards (dt={dt})")
        self._now += float(dt)

    # A SimClock is also a Simulation of an empty world: stepping it only advances time.
    def step(self, dt: float) -> None:
        self.advance(dt)

    def __repr__(self) -> str:
        return f"SimClock(now={self._now:.6g})"


#: Tolerance for sim-time comparisons (a tick period summed N times is not exactly N periods).
TIME_EPS = 1e-9
