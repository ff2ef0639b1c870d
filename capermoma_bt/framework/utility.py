"""Utility arbitration: UtilitySelector runs the child with the highest utility (ours, not BehaviorTree.CPP's).

A branch's utility is that of the first node in it that offers one (:func:`utility_of`; a skill offers
one by overriding :meth:`~capermoma_bt.framework.skill.Skill.utility`).
"""

from __future__ import annotations

from collections.abc import Sequence as SequenceT
from typing import Any

from py_trees.behaviour import Behaviour
from py_trees.common import Status

from capermoma_bt.framework.nodetype import ChildTicks, Control, halt


def utility_of(node: Behaviour) -> float | None:
    """A branch's utility: that of the first node in it (depth first, itself included) that offers one.

    A skill offers one by defining ``utility()`` (see :meth:`capermoma_bt.framework.skill.Skill.utility`);
    any other behaviour may define ``utility()`` too. ``None``: nothing in the branch is scored.
    """
    for behaviour in node.iterate():
        owner = getattr(behaviour, "skill", behaviour)
        fn = getattr(owner, "utility", None)
        if callable(fn):
            value = fn()
            if value is not None:
                return float(value)
    return None


class UtilitySelector(Control):
    """Every tick, run the child with the highest utility (its skill's utility()); SUCCESS when the chosen child succeeds, FAILURE when none is worth running.

    Not a BT.CPP node: the thesis' future work (a receding-horizon choice between exploring, mapping
    and grasping, scored every tick). Unscored children count as ``min_utility``; a RUNNING child keeps
    running unless another beats it by more than ``hysteresis``; a FAILURE rules that child out for
    the rest of the run and the next best is tried in the same tick.

    Ports:
        hysteresis (in float = 0.1): how much better another child must score to halt the running one
        min_utility (in float = 0.0): children scoring this or less are not run (unscored ones score this)
    """

    skipped_child_status = Status.FAILURE

    def __init__(self, name: str, children: SequenceT[Behaviour] | None = None, **values: Any) -> None:
        super().__init__(name, children, **values)
        self.hysteresis = self.min_utility = 0.0
        self.failed: set[int] = set()
        self.current: int | None = None
        self.utilities: list[float] = []

    def initialise(self) -> None:
        self.hysteresis = float(self.read("hysteresis"))
        self.min_utility = float(self.read("min_utility"))
        self.failed.clear()
        self.current = None

    def _scores(self) -> list[float]:
        scores = []
        for child in self.children:
            u = utility_of(child)
            scores.append(self.min_utility if u is None else u)
        self.utilities = scores
        return scores

    def decide(self) -> ChildTicks:
        scores = self._scores()
        while True:
            open_ = [i for i in range(len(self.children)) if i not in self.failed and scores[i] > self.min_utility]
            if not open_:
                return Status.FAILURE
            best = max(open_, key=lambda i: (scores[i], -i))
            if (
                self.current is not None
                and self.current in open_
                and self.current != best
                and scores[best] <= scores[self.current] + self.hysteresis
            ):
                best = self.current  # not better by enough: keep what is running
            if self.current is not None and self.current != best:
                halt(self.children[self.current])
            self.current = best
            status = yield from self.tick_child(self.children[best])
            if status != Status.FAILURE:
                return status
            self.failed.add(best)
            self.current = None

    def stop(self, new_status: Status = Status.INVALID) -> None:
        super().stop(new_status)
        self.current = None
