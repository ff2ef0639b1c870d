"""Decorators (exactly one child) with BehaviorTree.CPP v4 semantics, on the sim clock.

Each class declares its ports and builds itself (:mod:`capermoma_bt.framework.nodetype`).
docs/tree-files.md has one row per node beside BT.CPP's own description.
"""

from __future__ import annotations

from typing import Any

from py_trees.behaviour import Behaviour
from py_trees.common import Status

from capermoma_bt.framework.catalog import convert_literal
from capermoma_bt.framework.clock import TIME_EPS
from capermoma_bt.framework.nodetype import ChildTicks, Decorator, NodeBuild, halt
from capermoma_bt.framework.skill import InputPort

NowFn = Any


def status_named(name: str, skip: Status) -> Status:
    """A BT.CPP NodeStatus name as the py_trees status it stands for (SKIPPED: ``skip``)."""
    return {
        "SUCCESS": Status.SUCCESS,
        "FAILURE": Status.FAILURE,
        "RUNNING": Status.RUNNING,
        "SKIPPED": skip,
        "IDLE": skip,
    }[name]


class Inverter(Decorator):
    """SUCCESS becomes FAILURE and FAILURE becomes SUCCESS; RUNNING passes through."""

    def decide(self) -> ChildTicks:
        status = yield from self.tick_child()
        return {Status.SUCCESS: Status.FAILURE, Status.FAILURE: Status.SUCCESS}.get(status, status)


class ForceSuccess(Decorator):
    """Return SUCCESS whenever the child finishes; RUNNING passes through."""

    def decide(self) -> ChildTicks:
        status = yield from self.tick_child()
        return Status.RUNNING if status == Status.RUNNING else Status.SUCCESS


class ForceFailure(Decorator):
    """Return FAILURE whenever the child finishes; RUNNING passes through."""

    def decide(self) -> ChildTicks:
        status = yield from self.tick_child()
        return Status.RUNNING if status == Status.RUNNING else Status.FAILURE


class KeepRunningUntilFailure(Decorator):
    """Return RUNNING while the child succeeds (restarting it); FAILURE when it fails."""

    def decide(self) -> ChildTicks:
        status = yield from self.tick_child()
        return Status.FAILURE if status == Status.FAILURE else Status.RUNNING


class _CountedLoop(Decorator):
    """Runs the child again, in the same tick, each time it ends with ``repeat_on``, until that has
    happened ``count`` times (then ``repeat_on`` is the result); the other ending passes through at once.
    A count of -1 loops forever, one run per tick. RetryUntilSuccessful and Repeat are the two cases."""

    repeat_on: Status
    count_port = ""

    #: the run's count (read when it starts) and how many child runs it has counted
    limit: int = 0
    done: int = 0

    def initialise(self) -> None:
        self.limit = int(self.read(self.count_port))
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
    """Run the child again after each FAILURE, up to num_attempts attempts in all.

    Ports:
        num_attempts (in int): attempts in all (the first one included); -1 means forever
    """

    repeat_on = Status.FAILURE
    count_port = "num_attempts"

    @property
    def attempts(self) -> int:
        """Failed attempts so far in this run."""
        return self.done


class Repeat(_CountedLoop):
    """Run the child num_cycles times while it succeeds; a FAILURE stops and fails."""

    repeat_on = Status.SUCCESS
    count_port = "num_cycles"
    ports = (InputPort("num_cycles", int, required=True, description="successful runs needed; -1 means forever"),)

    @property
    def cycles(self) -> int:
        """Successful runs so far in this run."""
        return self.done


class Timeout(Decorator):
    """Halt the child and fail when it is still RUNNING msec milliseconds of sim time after it started.

    Ports:
        msec (in int): time limit in milliseconds of simulated time
    """

    #: the run's limit (read when it starts) and when it started (sim time)
    msec: int = 0
    started_at: float = 0.0

    def initialise(self) -> None:
        self.msec = int(self.read("msec"))
        self.started_at = self.now()
        self.feedback_message = ""

    def decide(self) -> ChildTicks:
        if self.now() - self.started_at >= self.msec / 1000.0 - TIME_EPS:
            halt(self.decorated)
            return self.fail_reason(f"timeout: child still running after {self.msec / 1000.0:g} s of sim time")
        return (yield from self.tick_child())


class Delay(Decorator):
    """Wait delay_msec milliseconds of sim time (RUNNING), then tick the child and return its status.

    Ports:
        delay_msec (in int): delay in milliseconds of simulated time before the child starts
    """

    #: the run's delay (read when it starts), when it started (sim time) and whether the delay is over
    delay_msec: int = 0
    started_at: float = 0.0
    delay_done: bool = False

    def initialise(self) -> None:
        self.delay_msec = int(self.read("delay_msec"))
        self.started_at = self.now()
        self.delay_done = False

    def decide(self) -> ChildTicks:
        if not self.delay_done:
            if self.now() - self.started_at < self.delay_msec / 1000.0 - TIME_EPS:
                return Status.RUNNING
            self.delay_done = True
        return (yield from self.tick_child())


class RunOnce(Decorator):
    """Run the child once; afterwards return SKIPPED (then_skip) or the status it finished with, without ticking it.

    Ports:
        then_skip (in bool = True): after the first run: true, skip; false, repeat the first result
    """

    #: the status the first run finished with (None until then)
    result: Status | None = None

    def decide(self) -> ChildTicks:
        if self.result is not None:
            return self.skip_status if bool(self.read("then_skip")) else self.result
        status = yield from self.tick_child()
        if status != Status.RUNNING:
            self.result = status
        return status


class Precondition(Decorator):
    """Tick the child when the script if is true (or the child is already running); else return the status else.

    Ports:
        if (in ScriptCode): a script; the child runs when it is true
        else (in NodeStatusName = "FAILURE"): what to return when the condition is false (SUCCESS, FAILURE, SKIPPED,
            RUNNING)
    """

    def decide(self) -> ChildTicks:
        if self.decorated.status != Status.RUNNING:
            script = self.script("if")
            env = self.build_info.script_env if self.build_info is not None else None
            if script is None or env is None or not script.test(env):
                return status_named(str(self.read("else")), self.skip_status)
        return (yield from self.tick_child())


class _Loop(Decorator):
    """Base of LoopInt/LoopBool/LoopDouble/LoopString (BT.CPP's LoopNode<T>)."""

    item_type: type = str

    def __init__(self, name: str, child: Behaviour) -> None:
        super().__init__(name, child)
        self.queue: list[Any] = []
        self.child_running = False

    def initialise(self) -> None:
        raw = self.read("queue", [])
        if isinstance(raw, str):
            raw = [p for p in raw.split(";") if p.strip()]
        self.queue = [self._item(v) for v in list(raw)]
        self.child_running = False

    def _item(self, value: Any) -> Any:
        if isinstance(value, str) and self.item_type is not str:
            return convert_literal(value, self.item_type)
        return self.item_type(value)

    def decide(self) -> ChildTicks:
        if not self.child_running:
            if not self.queue:
                return status_named(str(self.read("if_empty")), self.skip_status)
            self.write("value", self.queue.pop(0))
        status = yield from self.tick_child()
        self.child_running = status == Status.RUNNING
        return Status.FAILURE if status == Status.FAILURE else Status.RUNNING


def _loop(node_id: str, tp: type, type_word: str) -> type[_Loop]:
    """A loop decorator over values of ``tp``, its ports declared in its docstring like every other node's."""
    doc = f"""Pop the next {type_word} of queue into value and tick the child, one value per tick (RUNNING); FAILURE when the child fails; if_empty when no value is left.

    Ports:
        queue (in list[{tp.__name__}], required): the {type_word} values to loop over: a literal 1;2;3 or a {{key}}
            holding a list
        if_empty (in NodeStatusName = "SUCCESS"): what to return when the queue is empty (SUCCESS, FAILURE, SKIPPED)
        value (out {tp.__name__}): the value of this iteration
    """
    return type(node_id, (_Loop,), {"__doc__": doc, "item_type": tp, "__module__": __name__})


LoopInt = _loop("LoopInt", int, "integer")
LoopBool = _loop("LoopBool", bool, "boolean")
LoopDouble = _loop("LoopDouble", float, "number")
LoopString = _loop("LoopString", str, "string")


class _EntryUpdated(Decorator):
    """Base of SkipUnlessUpdated and WaitValueUpdate (BT.CPP's EntryUpdatedDecorator).

    Ports:
        entry (in BlackboardKey): the blackboard entry to watch
    """

    not_updated = "SKIPPED"

    #: the entry's version when last looked at, and whether the child is running
    seen: int | None = None
    running: bool = False

    def decide(self) -> ChildTicks:
        if not self.running:
            key = str(self.read("entry"))
            version = self.bound.blackboard.version(key)
            if version is None or version == self.seen:
                return status_named(self.not_updated, self.skip_status)
            self.seen = version
        status = yield from self.tick_child()
        self.running = status == Status.RUNNING
        return status


class SkipUnlessUpdated(_EntryUpdated):
    """Tick the child only when entry was written since this node last ran it; else SKIPPED."""


class WaitValueUpdate(_EntryUpdated):
    """RUNNING until entry is written (again) since this node last ran the child; then tick the child."""

    not_updated = "RUNNING"


class SubTreeNode(Decorator):
    """Include another BehaviorTree of the file, with its own blackboard scope; every other attribute remaps one of its keys.

    Ports:
        ID (in str): the BehaviorTree to include
        _autoremap (in bool = False): map every key of the subtree to the same-named key here
    """

    kind = "SubTree"
    min_children, max_children = 0, 0

    def __init__(self, name: str, child: Behaviour, *, subtree_id: str = "") -> None:
        super().__init__(name, child)
        self.subtree_id = subtree_id

    @classmethod
    def create(cls, build: NodeBuild) -> Behaviour:  # pragma: no cover - the builder expands SubTrees itself
        raise TypeError("a SubTree is expanded by the builder")

    def decide(self) -> ChildTicks:
        return (yield from self.tick_child())
