"""UtilitySelector: every tick the most useful child runs; hysteresis; failures rule a child out."""

from __future__ import annotations

from py_trees.common import Status
from test_nodes_semantics import Scripted, tick

from capermoma_bt.framework import nodes

S, F, R = Status.SUCCESS, Status.FAILURE, Status.RUNNING


class Scored(Scripted):
    """A scripted child whose utility the test sets."""

    def __init__(self, name, script, journal, utility):
        super().__init__(name, script, journal)
        self.value = utility

    def utility(self):
        return self.value


def test_runs_the_child_with_the_highest_utility():
    j: list[str] = []
    a, b = Scored("a", [R], j, 0.2), Scored("b", [R], j, 0.7)
    sel = nodes.UtilitySelector("u", [a, b])
    assert tick(sel) == R
    assert j == ["b:start", "b:R"]
    assert sel.utilities == [0.2, 0.7]


def test_switches_only_when_another_is_better_by_the_hysteresis_and_halts_the_running_one():
    j: list[str] = []
    a, b = Scored("a", [R], j, 0.6), Scored("b", [R], j, 0.5)
    sel = nodes.UtilitySelector("u", [a, b], hysteresis=0.2)
    tick(sel)
    b.value = 0.75  # better, but not by more than 0.2: a keeps running
    j.clear()
    tick(sel)
    assert j == ["a:R"]
    b.value = 0.9  # now better by 0.3: a is halted, b starts
    j.clear()
    tick(sel)
    assert j == ["a:stop:INVALID", "b:start", "b:R"]


def test_success_of_the_chosen_child_ends_it():
    j: list[str] = []
    sel = nodes.UtilitySelector("u", [Scored("a", [S], j, 0.9), Scored("b", [R], j, 0.1)])
    assert tick(sel) == S
    assert "b:start" not in j


def test_a_failed_child_is_ruled_out_and_the_next_best_runs_in_the_same_tick():
    j: list[str] = []
    a, b = Scored("a", [F], j, 0.9), Scored("b", [R], j, 0.4)
    sel = nodes.UtilitySelector("u", [a, b])
    assert tick(sel) == R
    assert j == ["a:start", "a:F", "a:stop:FAILURE", "b:start", "b:R"]
    j.clear()
    tick(sel)  # a still scores higher but failed in this run
    assert j == ["b:R"]


def test_fails_when_nothing_is_worth_running_and_unscored_children_are_never_chosen():
    j: list[str] = []
    sel = nodes.UtilitySelector("u", [Scored("a", [R], j, 0.0), Scripted("b", [R], j)])
    assert tick(sel) == F
    assert j == []


def test_a_branch_is_scored_by_its_first_scored_node():
    j: list[str] = []
    inner = nodes.Sequence("seq", [Scripted("x", [R], j), Scored("y", [R], j, 0.8)])
    sel = nodes.UtilitySelector("u", [Scored("a", [R], j, 0.5), inner])
    tick(sel)
    assert sel.utilities == [0.5, 0.8]
    assert j[0] == "x:start"
