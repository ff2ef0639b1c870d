"""The control nodes of tree files, with BehaviorTree.CPP v4 semantics (RecoveryNode: Nav2's).

Each node is a py_trees 2.6 behaviour. Where py_trees already behaves as BT.CPP, its class is used;
where it differs, the node is written here. In py_trees terms a BT.CPP *halt* is
``stop(Status.INVALID)`` of a RUNNING node, and BT.CPP's IDLE is py_trees' INVALID. Unlike BT.CPP, a
finished child keeps its SUCCESS/FAILURE status until it runs again (py_trees keeps it for
introspection; the next tick of that child starts a new run all the same, because py_trees calls
``initialise`` whenever a node is ticked while not RUNNING).

===========================  ====================================================================
BT.CPP / Nav2 ID             implementation and the mapping
===========================  ====================================================================
Sequence                     ``py_trees.composites.Sequence(memory=True)``: resumes at a RUNNING
                             child; a FAILURE ends the pass and the next run starts at child 1.
ReactiveSequence             ``py_trees.composites.Sequence(memory=False)``: every tick from child
                             1; a RUNNING or FAILURE child halts the children after it.
SequenceWithMemory           written here: as Sequence, but after a FAILURE the next run resumes at
                             the failed child (children before it are not ticked again); the index
                             is reset only when all children succeeded. As in BT.CPP v4 a halt does
                             not reset the index either.
Fallback                     ``py_trees.composites.Selector(memory=True)``.
ReactiveFallback             ``py_trees.composites.Selector(memory=False)``: a higher-priority child
                             that turns RUNNING or SUCCESS halts the lower-priority running one.
Parallel                     written here (py_trees' Parallel has policies, not thresholds):
                             BT.CPP's ParallelNode. Children that finished are not ticked again in
                             this run; after each child, SUCCESS when ``success_count`` children
                             succeeded, FAILURE when ``failure_count`` failed or success can no
                             longer be reached; then the RUNNING children are halted. Negative
                             counts mean ``n + count + 1`` (-1: all).
RetryUntilSuccessful         written here: py_trees' ``Retry`` waits a tick after each failure;
                             BT.CPP retries in the same tick. ``num_attempts`` counts every attempt
                             (the first included); -1 retries forever, one attempt per tick (so a
                             child that fails at once cannot hang a tick).
Repeat                       written here, as BT.CPP: the child again in the same tick after each
                             SUCCESS until ``num_cycles`` successes; FAILURE ends with FAILURE;
                             -1 repeats forever, one cycle per tick.
Timeout                      written here on the *sim* clock (py_trees' ``Timeout`` uses the wall
                             clock): the timer starts on the first tick of a run; on a tick at or
                             after ``msec`` of sim time with the child still RUNNING, the child is
                             halted and the node fails (reason recorded).
Delay                        written here on the sim clock: RUNNING (child not ticked) until
                             ``delay_msec`` of sim time passed since the first tick, then the
                             child's status.
Inverter                     ``py_trees.decorators.Inverter`` semantics (written on the same base).
ForceSuccess / ForceFailure  as py_trees' ``FailureIsSuccess`` / ``SuccessIsFailure``: a finished
                             child gives SUCCESS / FAILURE, RUNNING passes.
KeepRunningUntilFailure      as py_trees' ``SuccessIsRunning``: SUCCESS -> RUNNING (the child
                             restarts next tick), FAILURE -> FAILURE.
AlwaysSuccess/AlwaysFailure  leaves returning SUCCESS / FAILURE.
SetBlackboard                a leaf: writes ``value`` (a literal string, or the value of ``{key}``)
                             to ``output_key`` and succeeds.
RecoveryNode (Nav2)          written here after Nav2's recovery_node.cpp: tick child 1; SUCCESS ->
                             SUCCESS; RUNNING -> RUNNING; FAILURE -> if fewer than
                             ``number_of_retries`` recoveries ran, tick child 2 (same tick), else
                             FAILURE. Child 2 SUCCESS -> count one retry, tick child 1 again (same
                             tick); child 2 FAILURE -> FAILURE. Halting halts the running child and
                             resets the count.
UtilitySelector (ours)       written here (the thesis' future work; no BT.CPP counterpart): every
                             tick, the child with the highest utility (``Skill.utility()``) runs;
                             a running child yields only to one better by ``hysteresis``; SUCCESS
                             of the chosen child ends it; a failed child is ruled out for the run.
SubTree                      ``SubTreeNode``: passes its child's status; the blackboard scope is the
                             builder's business (:mod:`capermoma_bt.framework.builder`).
===========================  ====================================================================

Parameters of control nodes may be literals or ``{key}`` references (BT.CPP allows
``num_attempts="{n}"``): a :class:`~capermoma_bt.framework.skill.KeyRef` is read when the node
starts a run.
"""

from __future__ import annotations

from typing import Any, Callable, Generator, Iterator, Sequence as SequenceT

import py_trees
from py_trees.behaviour import Behaviour
from py_trees.common import Status

from capermoma_bt.framework.catalog import convert_literal
from capermoma_bt.framework.clock import TIME_EPS
from capermoma_bt.framework.skill import Constant, EventSink, KeyRef, TreeBlackboard

NowFn = Callable[[], float]
ChildTicks = Generator[Behaviour, None, Status]


def _halt(node: Behaviour) -> None:
    """BT.CPP halt: stop a RUNNING node (its RUNNING descendants are stopped with it)."""
    if node.status == Status.RUNNING:
        node.stop(Status.INVALID)


class _Params:
    """Resolves parameters that may be literals or blackboard references, at the start of a run."""

    def __init__(self, blackboard: TreeBlackboard | None) -> None:
        self._blackboard = blackboard

    def value(self, raw: Any, tp: type) -> Any:
        if isinstance(raw, KeyRef):
            if self._blackboard is None or raw.key not in self._blackboard:
                raise RuntimeError(f"blackboard key '{raw.key}' holds no value")
            raw = self._blackboard.get(raw.key)
        if isinstance(raw, Constant):
            raw = raw.value
        if isinstance(raw, str):
            return convert_literal(raw, tp)
        return tp(raw)


# ------------------------------------------------------------------------------------------------
# composites
# ------------------------------------------------------------------------------------------------

class Sequence(py_trees.composites.Sequence):
    """BT.CPP ``Sequence``: py_trees' Sequence with memory."""

    def __init__(self, name: str, children: SequenceT[Behaviour] | None = None) -> None:
        super().__init__(name=name, memory=True, children=list(children or []))


class ReactiveSequence(py_trees.composites.Sequence):
    """BT.CPP ``ReactiveSequence``: py_trees' Sequence without memory."""

    def __init__(self, name: str, children: SequenceT[Behaviour] | None = None) -> None:
        super().__init__(name=name, memory=False, children=list(children or []))


class Fallback(py_trees.composites.Selector):
    """BT.CPP ``Fallback``: py_trees' Selector with memory."""

    def __init__(self, name: str, children: SequenceT[Behaviour] | None = None) -> None:
        super().__init__(name=name, memory=True, children=list(children or []))


class ReactiveFallback(py_trees.composites.Selector):
    """BT.CPP ``ReactiveFallback``: py_trees' Selector without memory."""

    def __init__(self, name: str, children: SequenceT[Behaviour] | None = None) -> None:
        super().__init__(name=name, memory=False, children=list(children or []))


class _Control(py_trees.composites.Composite):
    """Base of the composites written here: ``decide()`` is a generator that returns the new status."""

    def __init__(self, name: str, children: SequenceT[Behaviour] | None = None) -> None:
        super().__init__(name=name, children=list(children or []))

    def decide(self) -> ChildTicks:  # pragma: no cover - abstract
        raise NotImplementedError
        yield

    def tick(self) -> Iterator[Behaviour]:
        if self.status != Status.RUNNING:
            self.initialise()
        status = yield from self.decide()
        if status != Status.RUNNING:
            self.stop(status)
        else:
            self.status = status
        yield self

    def tick_child(self, child: Behaviour) -> ChildTicks:
        self.current_child = child
        yield from child.tick()
        return child.status

    def halt_children(self) -> None:
        for child in self.children:
            _halt(child)

    def stop(self, new_status: Status = Status.INVALID) -> None:
        # Whatever the outcome, no child may be left RUNNING (BT.CPP resets children on finishing).
        self.halt_children()
        super().stop(new_status)


class SequenceWithMemory(_Control):
    """BT.CPP ``SequenceWithMemory``: after a FAILURE, resumes at the failed child."""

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


class Parallel(_Control):
    """BT.CPP ``ParallelNode`` with ``success_count`` and ``failure_count`` thresholds."""

    def __init__(self, name: str, children: SequenceT[Behaviour] | None = None, *,
                 success_count: Any = -1, failure_count: Any = 1,
                 blackboard: TreeBlackboard | None = None) -> None:
        super().__init__(name, children)
        self._raw = (success_count, failure_count)
        self._params = _Params(blackboard)
        self._done: set[int] = set()
        self._successes = 0
        self._failures = 0
        self.success_count = self.failure_count = 0
        if not any(isinstance(r, KeyRef) for r in self._raw):
            self._resolve()

    def _threshold(self, count: int) -> int:
        n = len(self.children)
        return max(n + count + 1, 0) if count < 0 else count

    def _resolve(self) -> None:
        self.success_count = self._threshold(self._params.value(self._raw[0], int))
        self.failure_count = self._threshold(self._params.value(self._raw[1], int))
        n = len(self.children)
        if self.success_count > n or self.failure_count > n:
            raise ValueError(f"Parallel '{self.name}': success_count {self.success_count} / failure_count "
                             f"{self.failure_count} exceed its {n} children")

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


class RecoveryNode(_Control):
    """Nav2's ``RecoveryNode``: child 1 is the action, child 2 the recovery, ``number_of_retries`` times."""

    def __init__(self, name: str, children: SequenceT[Behaviour] | None = None, *,
                 number_of_retries: Any = 1, blackboard: TreeBlackboard | None = None) -> None:
        super().__init__(name, children)
        if len(self.children) != 2:
            raise ValueError(f"RecoveryNode '{name}' needs exactly 2 children, has {len(self.children)}")
        self._raw = number_of_retries
        self._params = _Params(blackboard)
        self.number_of_retries = 0 if isinstance(number_of_retries, KeyRef) \
            else self._params.value(number_of_retries, int)
        self.retry_count = 0
        self.current_index = 0

    def initialise(self) -> None:
        self.number_of_retries = self._params.value(self._raw, int)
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


class UtilitySelector(_Control):
    """Runs, every tick, the child that is most worth running now (utility-based arbitration).

    Not a BT.CPP node: the thesis' future work (a receding-horizon choice between exploring, mapping
    and grasping, scored every tick). Each tick every child is scored (:func:`utility_of`; unscored
    children count as ``min_utility``); the best child that has not failed in this run is ticked. A
    RUNNING child keeps running unless another beats it by more than ``hysteresis`` (then it is halted
    and the other started), so the choice does not chatter. The node returns the chosen child's
    SUCCESS; a FAILURE rules that child out for the rest of the run and the next best is tried in the
    same tick; FAILURE when no child is left whose utility exceeds ``min_utility``.
    """

    def __init__(self, name: str, children: SequenceT[Behaviour] | None = None, *,
                 hysteresis: Any = 0.1, min_utility: Any = 0.0, blackboard: TreeBlackboard | None = None) -> None:
        super().__init__(name, children)
        self._raw = (hysteresis, min_utility)
        self._params = _Params(blackboard)
        self.hysteresis = self.min_utility = 0.0
        self.failed: set[int] = set()
        self.current: int | None = None
        self.utilities: list[float] = []

    def initialise(self) -> None:
        self.hysteresis = self._params.value(self._raw[0], float)
        self.min_utility = self._params.value(self._raw[1], float)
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
            if self.current is not None and self.current in open_ and self.current != best \
                    and scores[best] <= scores[self.current] + self.hysteresis:
                best = self.current  # not better by enough: keep what is running
            if self.current is not None and self.current != best:
                _halt(self.children[self.current])
            self.current = best
            status = yield from self.tick_child(self.children[best])
            if status != Status.FAILURE:
                return status
            self.failed.add(best)
            self.current = None

    def stop(self, new_status: Status = Status.INVALID) -> None:
        super().stop(new_status)
        self.current = None


# ------------------------------------------------------------------------------------------------
# decorators
# ------------------------------------------------------------------------------------------------

class _Decorator(py_trees.decorators.Decorator):
    """Base of the decorators: ``decide()`` chooses whether and how often to tick the child."""

    def decide(self) -> ChildTicks:  # pragma: no cover - abstract
        raise NotImplementedError
        yield

    def tick(self) -> Iterator[Behaviour]:
        if self.status != Status.RUNNING:
            self.initialise()
        status = yield from self.decide()
        if status != Status.RUNNING:
            self.stop(status)
        else:
            self.status = status
        yield self

    def tick_child(self) -> ChildTicks:
        yield from self.decorated.tick()
        return self.decorated.status

    def update(self) -> Status:  # not used: tick() decides
        return self.status


class Inverter(_Decorator):
    """SUCCESS <-> FAILURE; RUNNING passes."""

    def decide(self) -> ChildTicks:
        status = yield from self.tick_child()
        return {Status.SUCCESS: Status.FAILURE, Status.FAILURE: Status.SUCCESS}.get(status, status)


class ForceSuccess(_Decorator):
    """A finished child gives SUCCESS; RUNNING passes."""

    def decide(self) -> ChildTicks:
        status = yield from self.tick_child()
        return Status.RUNNING if status == Status.RUNNING else Status.SUCCESS


class ForceFailure(_Decorator):
    """A finished child gives FAILURE; RUNNING passes."""

    def decide(self) -> ChildTicks:
        status = yield from self.tick_child()
        return Status.RUNNING if status == Status.RUNNING else Status.FAILURE


class KeepRunningUntilFailure(_Decorator):
    """SUCCESS becomes RUNNING (the child starts again on the next tick); FAILURE ends it."""

    def decide(self) -> ChildTicks:
        status = yield from self.tick_child()
        return Status.FAILURE if status == Status.FAILURE else Status.RUNNING


class _CountedLoop(_Decorator):
    """Runs the child again, in the same tick, each time it ends with ``repeat_on``, until that has
    happened ``count`` times (then ``repeat_on`` is the result); the other ending passes through at once.
    A count of -1 loops forever, one run per tick. RetryUntilSuccessful and Repeat are the two cases."""

    repeat_on: Status

    def __init__(self, name: str, child: Behaviour, *, count: Any, blackboard: TreeBlackboard | None = None) -> None:
        super().__init__(name=name, child=child)
        self._raw = count
        self._params = _Params(blackboard)
        self.limit = 0
        self.done = 0

    def initialise(self) -> None:
        self.limit = self._params.value(self._raw, int)
        self.done = 0

    def decide(self) -> ChildTicks:
        while self.limit < 0 or self.done < self.limit:
            status = yield from self.tick_child()
            if status != self.repeat_on:
                return status
            self.done += 1
            if self.limit < 0:
                return Status.RUNNING
        return self.repeat_on


class RetryUntilSuccessful(_CountedLoop):
    """Up to ``num_attempts`` attempts, retried in the same tick (-1: forever, one attempt per tick)."""

    repeat_on = Status.FAILURE

    def __init__(self, name: str, child: Behaviour, *, num_attempts: Any,
                 blackboard: TreeBlackboard | None = None) -> None:
        super().__init__(name, child, count=num_attempts, blackboard=blackboard)

    @property
    def attempts(self) -> int:
        """Failed attempts so far in this run."""
        return self.done


class Repeat(_CountedLoop):
    """``num_cycles`` successful runs of the child, repeated in the same tick (-1: forever, one per tick)."""

    repeat_on = Status.SUCCESS

    def __init__(self, name: str, child: Behaviour, *, num_cycles: Any,
                 blackboard: TreeBlackboard | None = None) -> None:
        super().__init__(name, child, count=num_cycles, blackboard=blackboard)

    @property
    def cycles(self) -> int:
        """Successful runs so far in this run."""
        return self.done


class Timeout(_Decorator):
    """Fail (halting the child) when the child is still RUNNING ``msec`` of sim time after the start."""

    def __init__(self, name: str, child: Behaviour, *, msec: Any, now: NowFn,
                 blackboard: TreeBlackboard | None = None, events: EventSink | None = None,
                 path: str | None = None) -> None:
        super().__init__(name=name, child=child)
        self._raw = msec
        self._params = _Params(blackboard)
        self._now = now
        self._events = events
        self.path = path or name
        self.msec = 0
        self.started_at = 0.0

    def initialise(self) -> None:
        self.msec = self._params.value(self._raw, int)
        self.started_at = self._now()
        self.feedback_message = ""

    def decide(self) -> ChildTicks:
        if self._now() - self.started_at >= self.msec / 1000.0 - TIME_EPS:
            _halt(self.decorated)
            reason = f"timeout: child still running after {self.msec / 1000.0:g} s of sim time"
            self.feedback_message = reason
            if self._events is not None:
                self._events.failure(self.path, reason, sim_time=self._now())
            return Status.FAILURE
        status = yield from self.tick_child()
        return status


class Delay(_Decorator):
    """RUNNING for ``delay_msec`` of sim time, then the child's status."""

    def __init__(self, name: str, child: Behaviour, *, delay_msec: Any, now: NowFn,
                 blackboard: TreeBlackboard | None = None) -> None:
        super().__init__(name=name, child=child)
        self._raw = delay_msec
        self._params = _Params(blackboard)
        self._now = now
        self.delay_msec = 0
        self.started_at = 0.0
        self.delay_done = False

    def initialise(self) -> None:
        self.delay_msec = self._params.value(self._raw, int)
        self.started_at = self._now()
        self.delay_done = False

    def decide(self) -> ChildTicks:
        if not self.delay_done:
            if self._now() - self.started_at < self.delay_msec / 1000.0 - TIME_EPS:
                return Status.RUNNING
            self.delay_done = True
        status = yield from self.tick_child()
        return status


class SubTreeNode(_Decorator):
    """A ``<SubTree>``: its status is its child's."""

    def __init__(self, name: str, child: Behaviour, *, subtree_id: str = "") -> None:
        super().__init__(name=name, child=child)
        self.subtree_id = subtree_id

    def decide(self) -> ChildTicks:
        status = yield from self.tick_child()
        return status


# ------------------------------------------------------------------------------------------------
# leaves
# ------------------------------------------------------------------------------------------------

class AlwaysSuccess(Behaviour):
    def update(self) -> Status:
        return Status.SUCCESS


class AlwaysFailure(Behaviour):
    def update(self) -> Status:
        return Status.FAILURE


class SetBlackboard(Behaviour):
    """Write ``value`` (a literal, or the value held by another key) to ``output_key``; SUCCESS."""

    def __init__(self, name: str, *, blackboard: TreeBlackboard, output_key: str,
                 value: Constant | KeyRef, path: str | None = None) -> None:
        super().__init__(name=name)
        self._blackboard = blackboard
        self.output_key = output_key
        self.value = value
        self.path = path or name

    def update(self) -> Status:
        if isinstance(self.value, KeyRef):
            if self.value.key not in self._blackboard:
                self.feedback_message = f"blackboard key '{self.value.key}' holds no value"
                return Status.FAILURE
            value = self._blackboard.get(self.value.key)
        else:
            value = self.value.value
        self._blackboard.set(self.output_key, value, node=self.path, port="output_key")
        return Status.SUCCESS


#: The composite node IDs (any number of children) implemented here, by BT.CPP ID.
COMPOSITES: dict[str, type] = {
    "Sequence": Sequence, "ReactiveSequence": ReactiveSequence, "SequenceWithMemory": SequenceWithMemory,
    "Fallback": Fallback, "ReactiveFallback": ReactiveFallback, "Parallel": Parallel,
    "RecoveryNode": RecoveryNode, "UtilitySelector": UtilitySelector,
}
#: The decorator node IDs (one child), by BT.CPP ID.
DECORATORS: dict[str, type] = {
    "Inverter": Inverter, "ForceSuccess": ForceSuccess, "ForceFailure": ForceFailure,
    "KeepRunningUntilFailure": KeepRunningUntilFailure, "RetryUntilSuccessful": RetryUntilSuccessful,
    "Repeat": Repeat, "Timeout": Timeout, "Delay": Delay,
}
#: The leaf node IDs of the framework (SetBlackboard is built by the builder: it needs key resolution).
LEAVES: dict[str, type] = {"AlwaysSuccess": AlwaysSuccess, "AlwaysFailure": AlwaysFailure,
                           "SetBlackboard": SetBlackboard}
