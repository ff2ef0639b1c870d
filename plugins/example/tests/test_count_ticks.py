"""The example plugin, tested as a plugin author would: a one-node tree on the stand-in robot."""

from capermoma_bt.framework.builder import build_tree
from capermoma_bt.framework.model import NodeModel, TreeDefinition, TreeDocument
from capermoma_bt.framework.registry import load_plugins
from capermoma_bt.framework.skill import Status
from capermoma_bt.testing import standin_context


def _doc(**params: str) -> TreeDocument:
    root = NodeModel("CountTicks", params=dict(params))
    return TreeDocument(trees={"Main": TreeDefinition("Main", root)}, main_tree="Main")


def test_counts_to_ticks_and_writes_count():
    plugins = load_plugins()
    assert plugins.skills["CountTicks"].distribution == "capermoma-bt-example"
    context, robot = standin_context(seed=0)
    built = build_tree(_doc(ticks="3", count="{n}"), plugins.catalog(), plugins.skill_classes(), context)
    statuses = []
    for _ in range(3):
        built.tree.tick()
        statuses.append(built.root.status)
        robot.step(0.1)
    assert statuses == [Status.RUNNING, Status.RUNNING, Status.SUCCESS]
    assert built.blackboard.get("/n") == 3


def test_zero_ticks_fails_the_node_with_the_reason():
    plugins = load_plugins()
    context, _ = standin_context(seed=0)
    built = build_tree(_doc(ticks="0"), plugins.catalog(), plugins.skill_classes(), context)
    built.tree.tick()
    assert built.root.status == Status.FAILURE
    failures, _, _ = built.events.drain()
    assert failures[0].reason == "start() raised ValueError: ticks must be at least 1, not 0"
