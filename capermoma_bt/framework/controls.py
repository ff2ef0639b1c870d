"""Control nodes (any number of children) with BehaviorTree.CPP v4 semantics; RecoveryNode is Nav2's.

Each class declares its ports and builds itself (:mod:`capermoma_bt.framework.nodetype`); the
registry registers them under their BT.CPP IDs exactly as it registers a plugin's nodes.
docs/tree-files.md has one row per node beside BT.CPP's own description. In py_trees terms a BT.CPP
*halt* is ``stop(Status.INVALID)`` of a RUNNING node and BT.CPP's IDLE is py_trees' INVALID. Unlike
BT.CPP, a finished child keeps its SUCCESS/FAILURE status until it runs again (py_trees keeps it for
introspection; the next tick of that child starts a new run all the same).
"""

from __future__ import annotations

from collections.abc import Sequence as SequenceT
from typing import Any, ClassVar

import py_trees
from py_trees.behaviour import Behaviour
from py_trees.common import Status

from capermoma_bt.framework.nodetype import ChildTicks, Control, TreeNode, halt
from capermoma_bt.framework.skill import InputPort, TreeBlackboard

# ------------------------------------------------------------------------- py_trees' own composites


class _PyTreesComposite(TreeNode):
    """BT.CPP's sequences and fallbacks on py_trees' own composites: they differ in py_trees' ``memory`` only."""

    kind, min_children, max_children = "Control", 1, None
    #: py_trees' memory flag: True resumes at a RUNNING child, False starts from the first child every tick
    remembers: ClassVar[bool] = True

    def __init__(self, name: str, children: SequenceT[Behaviour] | None = None) -> None:
        super().__init__(name=name, memory=self.remembers, children=list(children or []))  # type: ignore[call-arg]
        self.init_ports({})


class Sequence(_PyTreesComposite, py_trees.composites.Sequence):
    """Tick children in order; remembers a RUNNING child and resumes there; any FAILURE restarts from the first child next time."""

    remembers = True


class ReactiveSequence(_PyTreesComposite, py_trees.composites.Sequence):
    """Tick children in order from the first one on every tick; a FAILURE or RUNNING stops the pass and halts the children after it."""

    remembers = False


class Fallback(_PyTreesComposite, py_trees.composites.Selector):
    """Try children in order until one succeeds; remembers a RUNNING child and resumes there."""

    remembers = True
    skipped_child_status = Status.FAILURE


class ReactiveFallback(_PyTreesComposite, py_trees.composites.Selector):
    """Try children in order from the first one on every tick; a SUCCESS or RUNNING stops the pass and halts the children after it."""

    remembers = False
    skipped_child_status = Status.FAILURE


# ------------------------------------------------------------------------- written here


class SequenceWithMemory(Control):
    """Like Sequence, but after a FAILURE it resumes at the failed child instead of the first."""

    def __init__(self, name: str, children: SequenceT[Behaviour] | None = None) -> None:
        super().__init__(name, children)
        self.index = 0

    def decide(self) -> ChildTicks:
        while self.index < len(self.children):
            status = yield from self.tick_child(self.children[self.index])
            if status == Status.RUNNING:
                return Status.RUNNING
            if status == Status.FAILURE:
                return Status.FAILURE  # index kept: the next run starts at this child
            self.index += 1
        self.index = 0
        return Status.SUCCESS


class AsyncSequence(Control):
    """Sequence that returns RUNNING after each child that succeeds (one child per tick), so other branches get ticks."""

    def __init__(self, name: str, children: SequenceT[Behaviour] | None = None) -> None:
        super().__init__(name, children)
        self.index = 0

    def initialise(self) -> None:
        self.index = 0

    def decide(self) -> ChildTicks:
        status = yield from self.tick_child(self.children[self.index])
        if status == Status.SUCCESS:
            self.index += 1
            return Status.SUCCESS if self.index >= len(self.children) else Status.RUNNING
        return status


class AsyncFallback(Control):
    """Fallback that returns RUNNING after each child that fails (one child per tick), so other branches get ticks."""

    skipped_child_status = Status.FAILURE

    def __init__(self, name: str, children: SequenceT[Behaviour] | None = None) -> None:
        super().__init__(name, children)
        self.index = 0

    def initialise(self) -> None:
        self.index = 0

    def decide(self) -> ChildTicks:
        status = yield from self.tick_child(self.children[self.index])
        if status == Status.FAILURE:
            self.index += 1
            return Status.FAILURE if self.index >= len(self.children) else Status.RUNNING
        return status


def _threshold(count: int, n: int) -> int:
    """BT.CPP's thresholds: a negative count means ``n + count + 1`` (-1: all)."""
    return max(n + count + 1, 0) if count < 0 else count


class Parallel(Control):
    """Tick all children every tick; SUCCESS once success_count succeeded, FAILURE once failure_count failed (or success_count can no longer be reached)."""

    ports = (
        InputPort("success_count", int, default=-1, description="children that must succeed; -1 means all of them"),
        InputPort(
            "failure_count",
            int,
            default=1,
            description="children that must fail for the Parallel to fail; -1 means all",
        ),
    )

    def __init__(
        self,
        name: str,
        children: SequenceT[Behaviour] | None = None,
        *,
        success_count: Any = None,
        failure_count: Any = None,
        blackboard: TreeBlackboard | None = None,
    ) -> None:
        super().__init__(name, children)
        self.init_ports({"success_count": success_count, "failure_count": failure_count}, blackboard=blackboard)
        self._done: set[int] = set()
        self._successes = self._failures = 0
        self.success_count = self.failure_count = 0
        self.check()

    def check(self) -> None:
        if self.bound.key_of("success_count") is None and self.bound.key_of("failure_count") is None:
            self._resolve()

    def _resolve(self) -> None:
        n = len(self.children)
        self.success_count = _threshold(int(self.read("success_count")), n)
        self.failure_count = _threshold(int(self.read("failure_count")), n)
        if self.success_count > n or self.failure_count > n:
            raise ValueError(
                f"Parallel '{self.name}': success_count {self.success_count} / failure_count "
                f"{self.failure_count} exceed its {n} children"
            )

    def initialise(self) -> None:
        self._resolve()
        self._done.clear()
        self._successes = self._failures = 0

    def decide(self) -> ChildTicks:
        n = len(self.children)
        for i, child in enumerate(self.children):
            if i not in self._done:
                status = yield from self.tick_child(child)
                if status == Status.SUCCESS:
                    self._done.add(i)
                    self._successes += 1
                elif status == Status.FAILURE:
                    self._done.add(i)
                    self._failures += 1
            if self._successes >= self.success_count:
                return Status.SUCCESS
            if n - self._failures < self.success_count or self._failures >= self.failure_count:
                return Status.FAILURE
        return Status.RUNNING


class ParallelAll(Control):
    """Tick every unfinished child each tick until all have finished; then FAILURE if at least max_failures failed, else SUCCESS."""

    ports = (
        InputPort("max_failures", int, default=1, description="failed children that make the node fail; -1 means all"),
    )

    def __init__(self, name: str, children: SequenceT[Behaviour] | None = None) -> None:
        super().__init__(name, children)
        self._done: dict[int, Status] = {}

    def initialise(self) -> None:
        self._done = {}

    def decide(self) -> ChildTicks:
        for i, child in enumerate(self.children):
            if i in self._done:
                continue
            status = yield from self.tick_child(child)
            if status in (Status.SUCCESS, Status.FAILURE):
                self._done[i] = status
        if len(self._done) < len(self.children):
            return Status.RUNNING
        failures = sum(1 for s in self._done.values() if s == Status.FAILURE)
        limit = _threshold(int(self.read("max_failures")), len(self.children))
        return Status.FAILURE if failures >= max(limit, 1) else Status.SUCCESS


class IfThenElse(Control):
    """Child 1 is the condition: on SUCCESS run child 2, on FAILURE child 3 (or fail without one); not reactive."""

    min_children, max_children = 2, 3

    def __init__(self, name: str, children: SequenceT[Behaviour] | None = None) -> None:
        super().__init__(name, children)
        self.branch = 0

    def initialise(self) -> None:
        self.branch = 0

    def decide(self) -> ChildTicks:
        if self.branch == 0:
            status = yield from self.tick_child(self.children[0])
            if status == Status.RUNNING:
                return Status.RUNNING
            if status == Status.SUCCESS:
                self.branch = 1
            elif len(self.children) == 3:
                self.branch = 2
            else:
                return Status.FAILURE
        return (yield from self.tick_child(self.children[self.branch]))


class WhileDoElse(Control):
    """Reactive: tick child 1 every tick; on SUCCESS run child 2 (halting 3), on FAILURE run child 3 (halting 2), or fail."""

    min_children, max_children = 2, 3

    def decide(self) -> ChildTicks:
        status = yield from self.tick_child(self.children[0])
        if status == Status.RUNNING:
            return Status.RUNNING
        if status == Status.SUCCESS:
            if len(self.children) == 3:
                halt(self.children[2])
            return (yield from self.tick_child(self.children[1]))
        halt(self.children[1])
        if len(self.children) == 3:
            return (yield from self.tick_child(self.children[2]))
        return Status.FAILURE


class TryCatch(Control):
    """Children 1..N-1 run as a Sequence (the try block); when one fails, the last child runs (the catch) and the node fails."""

    min_children = 2
    ports = (
        InputPort(
            "catch_on_halt",
            bool,
            default=False,
            description="also run the catch child when the node is halted during the try block",
        ),
    )

    def __init__(self, name: str, children: SequenceT[Behaviour] | None = None) -> None:
        super().__init__(name, children)
        self.index = 0
        self.in_catch = False

    def initialise(self) -> None:
        self.index = 0
        self.in_catch = False

    def decide(self) -> ChildTicks:
        if not self.in_catch:
            while self.index < len(self.children) - 1:
                status = yield from self.tick_child(self.children[self.index])
                if status == Status.RUNNING:
                    return Status.RUNNING
                if status == Status.FAILURE:
                    self.in_catch = True
                    break
                self.index += 1
            if not self.in_catch:
                return Status.SUCCESS
        status = yield from self.tick_child(self.children[-1])
        return Status.RUNNING if status == Status.RUNNING else Status.FAILURE

    def stop(self, new_status: Status = Status.INVALID) -> None:
        if (
            new_status == Status.INVALID
            and self.status == Status.RUNNING
            and not self.in_catch
            and bool(self.read("catch_on_halt"))
        ):
            self.halt_children()
            catch = self.children[-1]
            for _ in catch.tick():  # the cleanup runs once, now; if it is still running it is halted
                pass
        super().stop(new_status)


def _same_case(variable: Any, case: Any, enums: dict[str, int]) -> bool:
    """BT.CPP's Switch comparison: equal strings, equal numbers, or names of equal enum values."""
    a, b = str(variable).strip(), str(case).strip()
    if a == b:
        return True
    values = []
    for text in (a, b):
        if text in enums:
            values.append(float(enums[text]))
            continue
        try:
            values.append(float(text))
        except ValueError:
            return False
    return abs(values[0] - values[1]) < 1e-9


class _Switch(Control):
    """Base of SwitchN: run the child whose case_K equals variable, else the last (default) child; reactive."""

    cases = 0

    def __init__(self, name: str, children: SequenceT[Behaviour] | None = None) -> None:
        super().__init__(name, children)
        self.running: int | None = None

    def decide(self) -> ChildTicks:
        index = self.cases  # the default
        variable = self.read("variable", None)
        enums = dict(getattr(self.build_info, "enums", {}) or {}) if self.build_info is not None else {}
        if variable is not None:
            for k in range(self.cases):
                case = self.read(f"case_{k + 1}", None)
                if case is not None and _same_case(variable, case, enums):
                    index = k
                    break
        if self.running is not None and self.running != index:
            halt(self.children[self.running])
        status = yield from self.tick_child(self.children[index])
        self.running = index if status == Status.RUNNING else None
        return status

    def stop(self, new_status: Status = Status.INVALID) -> None:
        super().stop(new_status)
        self.running = None


def _switch(n: int) -> type[_Switch]:
    ports = (InputPort("variable", Any, required=False, description="the value to compare with the cases"),) + tuple(
        InputPort(f"case_{k}", str, required=False, description=f"the value that selects child {k}")
        for k in range(1, n + 1)
    )
    doc = (
        f"Run the child whose case_K equals variable (strings, numbers or enum names), else child {n + 1} "
        f"(the default); reactive: a change of variable halts the running child."
    )
    return type(
        f"Switch{n}",
        (_Switch,),
        {
            "__doc__": doc,
            "cases": n,
            "ports": ports,
            "min_children": n + 1,
            "max_children": n + 1,
            "__module__": __name__,
        },
    )


Switch2, Switch3, Switch4, Switch5, Switch6 = (_switch(n) for n in range(2, 7))


class RecoveryNode(Control):
    """Nav2: run the first child; on FAILURE run the second (the recovery) and, if it succeeds, the first again, at most number_of_retries times."""

    min_children, max_children = 2, 2
    children_help = ("the action, then its recovery", "give it the action to try and the recovery to run when it fails")
    ports = (
        InputPort(
            "number_of_retries", int, default=1, description="how many times the recovery (second child) may run"
        ),
    )

    def __init__(
        self,
        name: str,
        children: SequenceT[Behaviour] | None = None,
        *,
        number_of_retries: Any = None,
        blackboard: TreeBlackboard | None = None,
    ) -> None:
        super().__init__(name, children)
        if len(self.children) != 2:
            raise ValueError(f"RecoveryNode '{name}' needs exactly 2 children, has {len(self.children)}")
        self.init_ports({"number_of_retries": number_of_retries}, blackboard=blackboard)
        self.number_of_retries = 0
        self.retry_count = 0
        self.current_index = 0

    def initialise(self) -> None:
        self.number_of_retries = int(self.read("number_of_retries"))
        self.retry_count = 0
        self.current_index = 0

    def decide(self) -> ChildTicks:
        action, recovery = self.children
        while self.retry_count <= self.number_of_retries:
            if self.current_index == 0:
                status = yield from self.tick_child(action)
                if status != Status.FAILURE:
                    return status  # SUCCESS or RUNNING
                if self.retry_count >= self.number_of_retries:
                    return Status.FAILURE
                self.current_index = 1
            else:
                status = yield from self.tick_child(recovery)
                if status != Status.SUCCESS:
                    return status  # FAILURE or RUNNING
                self.retry_count += 1
                self.current_index = 0
        return Status.FAILURE

    def stop(self, new_status: Status = Status.INVALID) -> None:
        super().stop(new_status)
        self.retry_count = 0
        self.current_index = 0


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
    """

    skipped_child_status = Status.FAILURE
    ports = (
        InputPort(
            "hysteresis",
            float,
            default=0.1,
            description="how much better another child must score to halt the running one",
        ),
        InputPort(
            "min_utility",
            float,
            default=0.0,
            description="children scoring this or less are not run (unscored ones score this)",
        ),
    )

    def __init__(
        self,
        name: str,
        children: SequenceT[Behaviour] | None = None,
        *,
        hysteresis: Any = None,
        min_utility: Any = None,
        blackboard: TreeBlackboard | None = None,
    ) -> None:
        super().__init__(name, children)
        self.init_ports({"hysteresis": hysteresis, "min_utility": min_utility}, blackboard=blackboard)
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


__all__ = [
    "Sequence",
    "ReactiveSequence",
    "Fallback",
    "ReactiveFallback",
    "SequenceWithMemory",
    "AsyncSequence",
    "AsyncFallback",
    "Parallel",
    "ParallelAll",
    "IfThenElse",
    "WhileDoElse",
    "TryCatch",
    "Switch2",
    "Switch3",
    "Switch4",
    "Switch5",
    "Switch6",
    "RecoveryNode",
    "UtilitySelector",
    "utility_of",
]
