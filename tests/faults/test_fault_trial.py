"""End to end: a skill that raises fails its node, not the program, and the tree's recovery goes on."""

from __future__ import annotations

import pytest

from capermoma_bt.app.sessions import standin_context
from capermoma_bt.errors import UserError
from capermoma_bt.faults.inject import FaultInjector
from capermoma_bt.framework.builder import build_tree
from capermoma_bt.framework.registry import load_plugins
from capermoma_bt.framework.runner import run_built
from capermoma_bt.framework.treefile import load_tree


def built_demo():
    context, sim = standin_context(seed=0)
    plugins = load_plugins()
    return build_tree(load_tree("trees/demo.xml"), plugins.catalog(), plugins.skill_classes(), context), sim


def test_a_raising_skill_fails_its_node_and_the_recovery_node_retries():
    built, sim = built_demo()
    injector = FaultInjector("skill_raise:node=MoveBase:tick=3", seed=0, clock=sim.now)
    injector.install_tree(built)
    result = run_built(built, sim, max_sim_time=200.0)
    raised = [f for f in result.failures if "InjectedFault" in f["reason"]]
    assert len(raised) == 1  # once
    assert raised[0]["node"] == "Demo/Leg1/DriveOrRecover/Timeout/MoveBase"
    assert "Traceback" in raised[0]["exception"]  # recorded for the tick log
    assert result.outcome == "SUCCESS"  # Leg1's RecoveryNode recovered; the patrol went on to the end
    assert injector.metrics()["fault_counts"] == {"skill_raise": 1}
    assert "tick 3 raises" in injector.metrics()["fault_events"][0]


def test_an_unknown_node_is_refused_with_the_names_the_tree_has():
    built, sim = built_demo()
    with pytest.raises(UserError, match="no skill node 'MoveBse'; did you mean 'MoveBase'"):
        FaultInjector("skill_raise:node=MoveBse", seed=0, clock=sim.now).install_tree(built)


def test_a_seeded_tick_is_the_same_for_the_same_seed():
    ticks = {FaultInjector("skill_raise", seed=s, clock=lambda: 0.0).faults["skill_raise"].at_tick for s in (1, 1)}
    assert len(ticks) == 1 and 1 <= ticks.pop() <= 10
