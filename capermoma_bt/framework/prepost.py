"""BehaviorTree.CPP v4's pre- and post-conditions: the ``_skipIf``... attributes any node may carry.

=================  ================================================================================
attribute          semantics (BT.CPP ``TreeNode::checkPreConditions`` / ``checkPostConditions``)
=================  ================================================================================
``_failureIf``     checked before a run starts: true -> the node returns FAILURE without running
``_successIf``     checked before a run starts: true -> SUCCESS without running
``_skipIf``        checked before a run starts: true -> SKIPPED without running
``_while``         before a run: false -> SKIPPED; while RUNNING: false -> the node is halted, SKIPPED
``_onSuccess``     a script run after the node returned SUCCESS
``_onFailure``     a script run after the node returned FAILURE
``_post``          a script run after the node returned SUCCESS or FAILURE
``_onHalted``      a script run after the node was halted
=================  ================================================================================

The preconditions are checked in this order (failure, success, skip, while); a node they settle is
not ticked and runs no post-condition. SKIPPED is the node's ``skip_status`` (see
:mod:`capermoma_bt.framework.nodetype`). The wrapping keeps the tree's shape: the node's own ``tick``
and ``stop`` are wrapped on the instance, so the tick log and the view show the node itself.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping

from py_trees.behaviour import Behaviour
from py_trees.common import Status

from capermoma_bt.framework.script import Script, ScriptEnv, ScriptRuntimeError

PRECONDITIONS = ("_failureIf", "_successIf", "_skipIf", "_while")
POSTCONDITIONS = ("_onSuccess", "_onFailure", "_post", "_onHalted")


def attach_conditions(
    behaviour: Behaviour,
    scripts: Mapping[str, Script],
    env: ScriptEnv,
    *,
    skip_status: Status,
    on_error: Callable[[str], None],
) -> None:
    """Make ``behaviour`` honour the pre/post-condition ``scripts`` (attribute name -> compiled script).

    Args:
        behaviour: the built node.
        scripts: the node's condition attributes, compiled.
        env: its blackboard scope.
        skip_status: what SKIPPED means under its parent.
        on_error: called with the reason when a condition script fails at run time (the node then fails).
    """
    original_tick = behaviour.tick
    original_stop = behaviour.stop

    def test(name: str) -> bool:
        return scripts[name].test(env)

    def run(name: str) -> None:
        if name in scripts:
            scripts[name].run(env)

    def settled() -> Status | None:
        if behaviour.status != Status.RUNNING:
            if "_failureIf" in scripts and test("_failureIf"):
                return Status.FAILURE
            if "_successIf" in scripts and test("_successIf"):
                return Status.SUCCESS
            if "_skipIf" in scripts and test("_skipIf"):
                return skip_status
            if "_while" in scripts and not test("_while"):
                return skip_status
            return None
        if "_while" in scripts and not test("_while"):
            behaviour.stop(Status.INVALID)  # a halt, with _onHalted
            return skip_status
        return None

    def tick() -> Iterator[Behaviour]:
        try:
            forced = settled()
        except (ScriptRuntimeError, ValueError, TypeError) as err:
            on_error(f"pre-condition script: {err}")
            forced = Status.FAILURE
        if forced is not None:
            if behaviour.status == Status.RUNNING:
                original_stop(Status.INVALID)
            behaviour.status = forced
            yield behaviour
            return
        yield from original_tick()
        status = behaviour.status
        try:
            if status == Status.SUCCESS:
                run("_onSuccess")
            elif status == Status.FAILURE:
                run("_onFailure")
            if status in (Status.SUCCESS, Status.FAILURE):
                run("_post")
        except (ScriptRuntimeError, ValueError, TypeError) as err:
            on_error(f"post-condition script: {err}")
            behaviour.status = Status.FAILURE

    def stop(new_status: Status = Status.INVALID) -> None:
        halted = new_status == Status.INVALID and behaviour.status == Status.RUNNING
        original_stop(new_status)
        if halted:
            try:
                run("_onHalted")
            except (ScriptRuntimeError, ValueError, TypeError) as err:
                on_error(f"_onHalted script: {err}")

    behaviour.tick = tick  # type: ignore[method-assign]
    behaviour.stop = stop  # type: ignore[method-assign]


def condition_scripts(params: Mapping[str, str]) -> dict[str, str]:
    """The pre/post-condition attributes among a node's attributes."""
    return {k: v for k, v in params.items() if k in PRECONDITIONS or k in POSTCONDITIONS}
