"""OMPL planning that stops on work done, not on the clock, and OMPL's seeding.

A plan's ``time_limit`` is turned into a number of validity checks (:class:`WorkBudget`) so that a
seed gives the same plan however busy the machine is; wall time is only a hang guard. Shared by the
base planner (:mod:`~capermoma_bt.planning.navigation`) and the arm planner
(:mod:`~capermoma_bt.planning.arm_motion`).
"""

from __future__ import annotations

import time

from capermoma_bt.errors import WallClockGuard


def _ompl_seed(seed: int) -> int:
    # OMPL ignores a seed of 0; any fixed, positive mapping keeps runs reproducible
    return int(seed) % 2_147_483_646 + 1


def seed_ompl(seed: int) -> None:
    """Seed OMPL's generator of per-instance seeds (silencing its "already started" notice).

    OMPL re-seeds its seed sequence even after sampling has begun, so instances created after
    this call (planner, samplers, simplifier) draw the same numbers for the same seed.
    """
    from ompl import util as ou  # noqa: PLC0415 - OMPL is imported on first plan; tree tooling never loads it

    level = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_NONE)
    try:
        ou.RNG.setSeed(_ompl_seed(seed))
    finally:
        ou.setLogLevel(level)


#: Validity checks per second of ``time_limit``: the planners stop on work done, not on the clock.
NAV_CHECKS_PER_SECOND = 600_000
#: A plan is cut off after this many times its ``time_limit`` of wall time whatever the work done,
#: and never before :data:`WALL_CAP_MIN_S` (a guard against a hang, never reached in normal runs).
#: Reaching it ends the run (:class:`~capermoma_bt.errors.WallClockGuard`): it never hands a skill
#: another plan.
WALL_CAP_FACTOR = 10.0
#: The guard's floor in wall seconds: a machine out of memory and cores stalls a process for
#: seconds (measured: 2.5 s between two validity checks at a load of 15 on two cores), which is
#: no hang.
WALL_CAP_MIN_S = 60.0


class WorkBudget:
    """A counter of validity checks and an OMPL termination condition on it.

    Planning stops after ``time_limit * checks_per_second`` checks, the work a plan of
    ``time_limit`` seconds does on an unloaded machine, so that a seed gives the same plan (or the
    same failure) however busy the machine is. ``max(WALL_CAP_FACTOR * time_limit, WALL_CAP_MIN_S)``
    of wall time is only a hang guard: when it stops the planner, :meth:`check` raises
    :class:`~capermoma_bt.errors.WallClockGuard` instead of letting the cut-off plan (a function of
    the machine's load, not of the seed) reach the robot.

    Attributes:
        counter: ``[checks done]``; increment ``counter[0]`` in the validity checker.
        ptc: the termination condition to hand to ``solve``.
    """

    def __init__(self, time_limit: float, checks_per_second: float, what: str = "planning") -> None:
        from ompl import base as ob  # noqa: PLC0415 - OMPL is imported on first plan; tree tooling never loads it

        self.counter = [0]
        self.what = what
        self.time_limit = float(time_limit)
        self.max_checks = max(1, int(time_limit * checks_per_second))
        counter, max_checks, clock = self.counter, self.max_checks, time.perf_counter
        self.wall_cap_s = max(WALL_CAP_FACTOR * time_limit, WALL_CAP_MIN_S)
        deadline = clock() + self.wall_cap_s
        tripped = self._tripped = [False]

        def done() -> bool:  # a closure, not a bound method: no cycle through OMPL's object
            if counter[0] >= max_checks:
                return True
            if clock() > deadline:
                # Raising inside OMPL's callback would cross C++; flag it and raise after solve().
                tripped[0] = True
                return True
            return False

        self.ptc = ob.PlannerTerminationCondition(done)

    @property
    def tripped(self) -> bool:
        """Whether the wall-clock guard stopped the planner."""
        return self._tripped[0]

    def check(self) -> None:
        """Raise :class:`~capermoma_bt.errors.WallClockGuard` if the wall-clock guard stopped the planner."""
        if self.tripped:
            raise WallClockGuard(
                f"{self.what} ran past {self.wall_cap_s:g} s of wall time (its budget: "
                f"{self.time_limit:g} s) after {self.counter[0]} of {self.max_checks} validity "
                "checks (the machine is starved or the planner hangs)"
            )


def work_budget(time_limit: float, checks_per_second: float, what: str = "planning") -> WorkBudget:
    """The :class:`WorkBudget` of a plan of ``time_limit`` seconds at ``checks_per_second``."""
    return WorkBudget(time_limit, checks_per_second, what)
