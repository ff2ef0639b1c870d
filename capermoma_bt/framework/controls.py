"""Sequences, fallbacks and parallels: control nodes (any number of children) with BehaviorTree.CPP v4
semantics. The branch-choosing controls are in :mod:`~capermoma_bt.framework.branching`, utility
arbitration in :mod:`~capermoma_bt.framework.utility`.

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

from capermoma_bt.framework.nodetype import ChildTicks, Control, TreeNode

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

    #: the child to tick (kept after a FAILURE)
    index: int = 0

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


class _OneChildPerTick(Control):
    """Ticks its children in order, one more each tick while they end with ``advance_on`` (returning
    RUNNING in between, so that other branches get ticks); the other ending passes through at once.
    AsyncSequence (advance on SUCCESS) and AsyncFallback (advance on FAILURE) are the two cases."""

    advance_on: ClassVar[Status]
    #: the child to tick
    index: int = 0

    def initialise(self) -> None:
        self.index = 0

    def decide(self) -> ChildTicks:
        status = yield from self.tick_child(self.children[self.index])
        if status == self.advance_on:
            self.index += 1
            return self.advance_on if self.index >= len(self.children) else Status.RUNNING
        return status


class AsyncSequence(_OneChildPerTick):
    """Sequence that returns RUNNING after each child that succeeds (one child per tick), so other branches get ticks."""

    advance_on = Status.SUCCESS


class AsyncFallback(_OneChildPerTick):
    """Fallback that returns RUNNING after each child that fails (one child per tick), so other branches get ticks."""

    advance_on = Status.FAILURE
    skipped_child_status = Status.FAILURE


def _threshold(count: int, n: int) -> int:
    """BT.CPP's thresholds: a negative count means ``n + count + 1`` (-1: all)."""
    return max(n + count + 1, 0) if count < 0 else count


class Parallel(Control):
    """Tick all children every tick; SUCCESS once success_count succeeded, FAILURE once failure_count failed (or success_count can no longer be reached).

    Ports:
        success_count (in int = -1): children that must succeed; -1 means all of them
        failure_count (in int = 1): children that must fail for the Parallel to fail; -1 means all
    """

    def __init__(self, name: str, children: SequenceT[Behaviour] | None = None, **values: Any) -> None:
        super().__init__(name, children, **values)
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
    """Tick every unfinished child each tick until all have finished; then FAILURE if at least max_failures failed, else SUCCESS.

    Ports:
        max_failures (in int = 1): failed children that make the node fail; -1 means all
    """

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
