"""Faults in the robot's software and actuation: wheel slip, a failing planner, a skill that raises."""

from __future__ import annotations

from typing import Any

from capermoma_bt.errors import UserError, did_you_mean
from capermoma_bt.faults.base import Fault


class WheelSlip(Fault):
    """``wheel_slip``: a velocity command is carried out at a seeded fraction in [1 - 2 loss, 1] of it
    (one fraction for the x-y motion, one for the rotation)."""

    def scale(self, vx: float, vy: float, wz: float) -> tuple[float, float, float]:
        loss = float(self.p["loss"])
        kxy = 1.0 - 2.0 * loss * float(self.rng.random())
        kw = 1.0 - 2.0 * loss * float(self.rng.random())
        if loss > 0.0 and (vx or vy or wz):
            self.count += 1
        return vx * kxy, vy * kxy, wz * kw


class PlannerFail(Fault):
    """``planner_fail``: the first ``calls`` calls of the arm's motion planner return no path."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.calls = 0

    def fails(self, planner: str) -> bool:
        self.calls += 1
        if self.calls <= int(self.p["calls"]):
            self.count += 1
            self.record(f"{planner} planner call {self.calls} fails")
            return True
        return False


class InjectedFault(RuntimeError):
    """The exception a ``skill_raise`` fault raises inside a skill's tick."""


#: A seeded ``skill_raise`` tick is one of the node's first this many ticks.
SEEDED_TICKS = 10


class SkillRaise(Fault):
    """``skill_raise``: the ``tick``-th step of node ``node`` (counted over all its runs) raises once."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        tick = int(self.p["tick"])
        self.at_tick = tick if tick > 0 else int(self.rng.integers(1, SEEDED_TICKS + 1))
        self.ticks = 0

    def install_tree(self, built: Any) -> None:
        """Wrap the step of every skill node the name matches (its name, type ID or path).

        Raises:
            UserError: no skill node of the tree matches (the names it has, did you mean ...?).
        """
        want = str(self.p["node"])
        skills = [info for info in built.nodes if hasattr(info.behaviour, "skill")]
        matched = [info for info in skills if want in (info.behaviour.name, info.node_id, info.path)]
        if not matched:
            names = sorted({info.behaviour.name for info in skills} | {info.node_id for info in skills})
            raise UserError(
                f"fault skill_raise: the tree has no skill node '{want}'; "
                f"{did_you_mean(want, names, listing='its skill nodes:')}",
                where="--faults",
            )
        for info in matched:
            skill = info.behaviour.skill
            skill.step = self._wrap(skill, skill.step, info.path)

    def _wrap(self, skill: Any, step: Any, path: str):
        def step_with_fault():
            self.ticks += 1
            if self.ticks == self.at_tick:
                self.count += 1
                self.record(f"{path}: tick {self.ticks} raises")
                raise InjectedFault(f"injected fault skill_raise in {path} (tick {self.ticks})")
            return step()

        return step_with_fault
