"""The framework's own leaves (BehaviorTree.CPP v4 actions and conditions), on the sim clock.

Each class declares its ports and builds itself (:mod:`capermoma_bt.framework.nodetype`).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from py_trees.common import Status

from capermoma_bt.framework.catalog import ScriptCode
from capermoma_bt.framework.clock import TIME_EPS
from capermoma_bt.framework.nodetype import Leaf
from capermoma_bt.framework.script import ScriptRuntimeError
from capermoma_bt.framework.skill import Constant, InputPort, KeyRef, TreeBlackboard


class AlwaysSuccess(Leaf):
    """Return SUCCESS."""

    def update(self) -> Status:
        return Status.SUCCESS


class AlwaysFailure(Leaf):
    """Return FAILURE."""

    def update(self) -> Status:
        return Status.FAILURE


class SetBlackboard(Leaf):
    """Write value to the blackboard entry output_key and return SUCCESS.

    Ports:
        value (in Any): the value to write: a literal or a {key} to copy
        output_key (out BlackboardKey): the entry to write, as {key} (a bare key name is accepted, as in BT.CPP)
    """

    # output_key is required in tree files although an output port
    @classmethod
    def all_ports(cls) -> dict[str, Any]:
        ports = super().all_ports()
        ports["output_key"] = replace(ports["output_key"], required=True, value_from="value")
        return ports

    def __init__(
        self,
        name: str,
        *,
        blackboard: TreeBlackboard | None = None,
        output_key: str | None = None,
        value: Constant | KeyRef | None = None,
        path: str | None = None,
    ) -> None:
        super().__init__(name)
        self.init_ports(
            {"output_key": Constant(output_key) if output_key else None, "value": value},
            blackboard=blackboard,
            path=path,
        )

    def update(self) -> Status:
        key_binding = self.bound.bindings.get("output_key")
        key = key_binding.value if isinstance(key_binding, Constant) else None
        if not key:
            return self.fail_reason("SetBlackboard has no output_key")
        value_binding = self.bound.bindings.get("value")
        if isinstance(value_binding, KeyRef):
            if value_binding.key not in self.bound.blackboard:
                return self.fail_reason(f"blackboard key '{value_binding.key}' holds no value")
            value = self.bound.blackboard.get(value_binding.key)
        else:
            value = value_binding.value if isinstance(value_binding, Constant) else None
        self.bound.blackboard.set(key, value, node=self.path, port="output_key")
        return Status.SUCCESS


class UnsetBlackboard(Leaf):
    """Remove the blackboard entry key (it holds no value afterwards); SUCCESS.

    Ports:
        key (in BlackboardKey): the entry to remove
    """

    def update(self) -> Status:
        self.bound.blackboard.unset(str(self.read("key")))
        return Status.SUCCESS


class _Scripted(Leaf):
    ports = (InputPort("code", ScriptCode, required=True, description="the script to run"),)

    def run_script(self) -> Any:
        script = self.script("code")
        env = self.build_info.script_env if self.build_info is not None else None
        if script is None or env is None:
            raise ScriptRuntimeError("the script was not compiled (the node was not built from a tree file)")
        return script


class Script(_Scripted):
    """Run the script code (assignments to blackboard entries, ...) and return SUCCESS; FAILURE if it cannot run."""

    def update(self) -> Status:
        try:
            self.run_script().run(self.build_info.script_env)  # type: ignore[union-attr]
        except (ScriptRuntimeError, ValueError, TypeError) as err:
            return self.fail_reason(f"script: {err}")
        return Status.SUCCESS


class ScriptCondition(_Scripted):
    """SUCCESS when the script code is true, else FAILURE."""

    kind = "Condition"

    def update(self) -> Status:
        try:
            env = self.build_info.script_env if self.build_info is not None else None
            return Status.SUCCESS if self.run_script().test(env) else Status.FAILURE
        except (ScriptRuntimeError, ValueError, TypeError) as err:
            return self.fail_reason(f"script: {err}")


class Sleep(Leaf):
    """RUNNING for msec milliseconds of sim time, then SUCCESS; a halt stops the timer.

    Ports:
        msec (in int): how long to sleep, milliseconds of sim time
    """

    #: when the wait ends (sim time)
    until: float = 0.0

    def initialise(self) -> None:
        self.until = self.now() + int(self.read("msec")) / 1000.0

    def update(self) -> Status:
        return Status.SUCCESS if self.now() >= self.until - TIME_EPS else Status.RUNNING


class WasEntryUpdated(Leaf):
    """SUCCESS when the blackboard entry was written since this node's last tick, else FAILURE.

    Ports:
        entry (in BlackboardKey): the blackboard entry to watch
    """

    kind = "Condition"

    #: the entry's version when last looked at
    seen: int | None = None

    def update(self) -> Status:
        version = self.bound.blackboard.version(str(self.read("entry")))
        if version is None or version == self.seen:
            return Status.FAILURE
        self.seen = version
        return Status.SUCCESS
