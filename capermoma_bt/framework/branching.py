"""Control nodes that choose a branch: IfThenElse, WhileDoElse, TryCatch, SwitchN (BehaviorTree.CPP v4),
and Nav2's RecoveryNode.

Like the sequences and fallbacks (:mod:`~capermoma_bt.framework.controls`), each class declares its
ports and builds itself (:mod:`capermoma_bt.framework.nodetype`); docs/tree-files.md has one row per
node beside BT.CPP's own description.
"""

from __future__ import annotations

from collections.abc import Sequence as SequenceT
from typing import Any

from py_trees.behaviour import Behaviour
from py_trees.common import Status

from capermoma_bt.framework.nodetype import ChildTicks, Control, halt
from capermoma_bt.framework.skill import InputPort


class IfThenElse(Control):
    """Child 1 is the condition: on SUCCESS run child 2, on FAILURE child 3 (or fail without one); not reactive."""

    min_children, max_children = 2, 3
    #: the child running after the condition (1 or 2); 0 while the condition decides
    branch: int = 0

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
    """Children 1..N-1 run as a Sequence (the try block); when one fails, the last child runs (the catch) and the node fails.

    Ports:
        catch_on_halt (in bool = False): also run the catch child when the node is halted during the try block
    """

    min_children = 2
    #: the try child to tick, and whether the catch child runs
    index: int = 0
    in_catch: bool = False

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
    #: the child that was RUNNING on the last tick (halted when another case is chosen)
    running: int | None = None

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
    """Nav2: run the first child; on FAILURE run the second (the recovery) and, if it succeeds, the first again, at most number_of_retries times.

    Ports:
        number_of_retries (in int = 1): how many times the recovery (second child) may run
    """

    min_children, max_children = 2, 2
    children_help = ("the action, then its recovery", "give it the action to try and the recovery to run when it fails")

    def __init__(self, name: str, children: SequenceT[Behaviour] | None = None, **values: Any) -> None:
        super().__init__(name, children, **values)
        if len(self.children) != 2:
            raise ValueError(f"RecoveryNode '{name}' needs exactly 2 children, has {len(self.children)}")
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
