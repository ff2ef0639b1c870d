"""BehaviorTree.CPP v4's built-in nodes, built from tree files of our own and ticked on the sim clock.

Each test states what BT.CPP's documentation says the node does and checks it tick by tick; scripts
(``<Script code="n += 1"/>``) make what ran visible on the blackboard.
"""

from __future__ import annotations

import pytest
from py_trees.common import Status
from runtime_helpers import TEST_SKILLS, load_xml_text, make_catalog

from capermoma_bt.errors import UserError
from capermoma_bt.framework.builder import build_tree
from capermoma_bt.testing import clock_context

S, F, R = Status.SUCCESS, Status.FAILURE, Status.RUNNING


class Run:
    """A built tree, its clock, and ``tick()`` that advances sim time by 0.1 s after each tick."""

    def __init__(self, tmp_path, body: str, *, validate: bool = True) -> None:
        context, self.clock = clock_context(seed=0)
        doc = load_xml_text(tmp_path, f'<BehaviorTree ID="Main">\n{body}\n</BehaviorTree>')
        self.built = build_tree(doc, make_catalog(), TEST_SKILLS, context, validate=validate)

    def tick(self, n: int = 1) -> Status:
        for _ in range(n):
            self.built.tree.tick()
            self.clock.advance(0.1)
        return self.built.root.status

    def __getitem__(self, key: str):
        return self.built.blackboard.get("/" + key)

    def has(self, key: str) -> bool:
        return "/" + key in self.built.blackboard

    def node(self, path: str):
        return self.built.node(path)


# ---- scripts as nodes ------------------------------------------------------------------------------


def test_script_assigns_and_script_condition_tests(tmp_path):
    run = Run(
        tmp_path,
        """
      <Sequence>
        <Script code="n := 2; n += 3; msg := 'n is ' .. n"/>
        <ScriptCondition code="n == 5 &amp;&amp; msg == 'n is 5'"/>
        <ScriptCondition code="n &gt; 10"/>
      </Sequence>""",
    )
    assert run.tick() == F
    assert run["n"] == 5 and run["msg"] == "n is 5"


def test_a_script_error_at_run_time_fails_the_node_with_its_reason(tmp_path):
    run = Run(tmp_path, '<Script code="missing = 3"/>')
    assert run.tick() == F
    failures, _, _ = run.built.events.drain()
    assert failures[0].reason.startswith("script: blackboard entry 'missing' does not exist yet")


def test_a_script_syntax_error_is_a_load_error_at_its_column(tmp_path):
    with pytest.raises(UserError, match=r"t.xml:4:27: script in 'code' of Script: expected a value"):
        Run(tmp_path, '  <Sequence>\n    <Script code="a := 1 +"/>\n  </Sequence>', validate=False)


def test_precondition_ticks_the_child_only_when_true_else_returns_else(tmp_path):
    run = Run(
        tmp_path,
        """
      <Sequence>
        <Script code="go := false"/>
        <Precondition if="go" else="SUCCESS"><Script code="ran := true"/></Precondition>
        <Precondition if="!go"><Script code="other := 1"/></Precondition>
      </Sequence>""",
    )
    assert run.tick() == S
    assert not run.has("ran") and run["other"] == 1


# ---- pre/post-condition attributes ----------------------------------------------------------------


def test_skip_if_counts_as_done_in_a_sequence_and_as_not_done_in_a_fallback(tmp_path):
    run = Run(
        tmp_path,
        """
      <Sequence>
        <Script code="a := 0; b := 0"/>
        <Script code="a := 1" _skipIf="true"/>
        <Fallback>
          <Script code="b := 1" _skipIf="true"/>
          <Script code="b := 2"/>
        </Fallback>
      </Sequence>""",
    )
    assert run.tick() == S
    assert (run["a"], run["b"]) == (0, 2)


def test_success_if_and_failure_if_settle_a_node_without_running_it(tmp_path):
    run = Run(
        tmp_path,
        """
      <Sequence>
        <Script code="x := 0"/>
        <Forever _successIf="x == 0"/>
        <Script code="x := 1" _failureIf="x &gt; 5"/>
        <Script code="x := 9" _failureIf="x == 1"/>
      </Sequence>""",
    )
    assert run.tick() == F
    assert run["x"] == 1


def test_while_halts_a_running_node_when_it_turns_false(tmp_path):
    run = Run(
        tmp_path,
        """
      <Parallel success_count="1" failure_count="2">
        <Forever _while="keep" _onHalted="halted := true"/>
        <Sequence>
          <Sleep msec="300"/>
          <Script code="keep := false"/>
          <Forever/>
        </Sequence>
      </Parallel>""",
    )
    run.built.blackboard.set("/keep", True)
    run.built.blackboard.set("/halted", False)
    assert run.tick(2) == R
    forever = run.node("Parallel/Forever").skill
    assert forever.stopped == [] and run["halted"] is False
    run.tick(3)
    assert forever.stopped == ["INVALID"] and run["halted"] is True


def test_on_success_on_failure_and_post(tmp_path):
    run = Run(
        tmp_path,
        """
      <Sequence>
        <Script code="s := 0; f := 0; p := 0"/>
        <AlwaysSuccess _onSuccess="s += 1" _onFailure="f += 1" _post="p += 1"/>
        <ForceSuccess><AlwaysFailure _onSuccess="s += 10" _onFailure="f += 1" _post="p += 1"/></ForceSuccess>
      </Sequence>""",
    )
    assert run.tick() == S
    assert (run["s"], run["f"], run["p"]) == (1, 1, 2)


# ---- leaves ----------------------------------------------------------------------------------------


def test_sleep_runs_for_msec_of_sim_time(tmp_path):
    run = Run(tmp_path, '<Sleep msec="250"/>')
    assert [run.tick() for _ in range(4)] == [R, R, R, S]


def test_unset_blackboard_removes_the_entry(tmp_path):
    run = Run(
        tmp_path,
        """
      <Sequence>
        <SetBlackboard value="3" output_key="k"/>
        <UnsetBlackboard key="k"/>
      </Sequence>""",
    )
    assert run.tick() == S and not run.has("k")


def test_was_entry_updated_sees_each_new_write_once(tmp_path):
    run = Run(
        tmp_path,
        """
      <Sequence>
        <SetBlackboard value="1" output_key="k" _skipIf="done"/>
        <Script code="done = true"/>
        <WasEntryUpdated entry="{k}"/>
      </Sequence>""",
        validate=False,
    )
    run.built.blackboard.set("/done", False)
    assert run.tick() == S
    assert run.tick() == F  # nothing wrote k since


# ---- controls --------------------------------------------------------------------------------------


def test_if_then_else_picks_a_branch_and_fails_without_else(tmp_path):
    run = Run(
        tmp_path,
        """
      <Sequence>
        <IfThenElse><AlwaysFailure/><Script code="a := 1"/><Script code="a := 2"/></IfThenElse>
        <IfThenElse><AlwaysSuccess/><Script code="b := 1"/></IfThenElse>
        <ForceSuccess><IfThenElse><AlwaysFailure/><Script code="c := 1"/></IfThenElse></ForceSuccess>
      </Sequence>""",
    )
    assert run.tick() == S
    assert (run["a"], run["b"], run.has("c")) == (2, 1, False)


def test_while_do_else_is_reactive_and_halts_the_other_branch(tmp_path):
    run = Run(
        tmp_path,
        """
      <Sequence>
        <WhileDoElse>
          <ScriptCondition code="c"/>
          <Forever name="do"/>
          <Forever name="else"/>
        </WhileDoElse>
      </Sequence>""",
        validate=False,
    )
    run.built.blackboard.set("/c", True)
    assert run.tick() == R
    do = run.node("Sequence/WhileDoElse/do").skill
    run.built.blackboard.set("/c", False)
    assert run.tick() == R
    assert do.stopped == ["INVALID"]


def test_try_catch_runs_the_catch_child_and_fails(tmp_path):
    run = Run(
        tmp_path,
        """
      <TryCatch>
        <Script code="t := 1"/>
        <AlwaysFailure/>
        <Script code="never := 1"/>
        <Script code="caught := true"/>
      </TryCatch>""",
    )
    assert run.tick() == F
    assert run["caught"] is True and not run.has("never")


def test_try_catch_runs_the_catch_child_on_halt_when_asked(tmp_path):
    run = Run(
        tmp_path,
        """
      <ReactiveSequence>
        <ScriptCondition code="go"/>
        <TryCatch catch_on_halt="true">
          <Forever/>
          <Script code="caught := true"/>
        </TryCatch>
      </ReactiveSequence>""",
        validate=False,
    )
    run.built.blackboard.set("/go", True)
    assert run.tick() == R
    run.built.blackboard.set("/go", False)
    assert run.tick() == F
    assert run["caught"] is True


def test_switch_runs_the_matching_case_or_the_default_and_halts_on_change(tmp_path):
    run = Run(
        tmp_path,
        """
      <Switch3 variable="{mode}" case_1="idle" case_2="2" case_3="go">
        <Script code="r := 'idle'"/>
        <Script code="r := 'two'"/>
        <Forever name="going"/>
        <Script code="r := 'default'"/>
      </Switch3>""",
        validate=False,
    )
    run.built.blackboard.set("/mode", "go")
    assert run.tick() == R
    run.built.blackboard.set("/mode", 2.0)  # numbers compare as numbers
    assert run.tick() == S and run["r"] == "two"
    assert run.node("Switch3/going").skill.stopped == ["INVALID"]
    run.built.blackboard.set("/mode", "other")
    assert run.tick() == S and run["r"] == "default"


def test_parallel_all_waits_for_every_child_then_counts_failures(tmp_path):
    run = Run(
        tmp_path,
        """
      <ParallelAll max_failures="2">
        <AlwaysFailure/>
        <Sleep msec="200"/>
        <Script code="x := 1"/>
      </ParallelAll>""",
    )
    assert [run.tick() for _ in range(3)] == [R, R, S]


def test_async_sequence_gives_the_tick_back_after_each_child(tmp_path):
    run = Run(
        tmp_path,
        """
      <AsyncSequence>
        <Script code="a := 1"/>
        <Script code="b := 1"/>
      </AsyncSequence>""",
    )
    assert run.tick() == R and not run.has("b")
    assert run.tick() == S and run["b"] == 1


def test_async_fallback_gives_the_tick_back_after_each_failure(tmp_path):
    run = Run(tmp_path, "<AsyncFallback><AlwaysFailure/><AlwaysFailure/></AsyncFallback>")
    assert [run.tick(), run.tick()] == [R, F]


# ---- decorators ------------------------------------------------------------------------------------


def test_run_once_skips_or_repeats_the_first_result(tmp_path):
    run = Run(
        tmp_path,
        """
      <Sequence>
        <RunOnce><Script code="n := 1" _skipIf="false"/></RunOnce>
        <RunOnce then_skip="false"><AlwaysSuccess _onSuccess="m := 1"/></RunOnce>
        <Script code="n += 10; m := 0"/>
      </Sequence>""",
        validate=False,
    )
    assert run.tick() == S
    assert run.tick() == S
    assert (run["n"], run["m"]) == (21, 0)  # the RunOnce children did not run again


def test_loop_int_pops_one_value_per_tick_then_if_empty(tmp_path):
    run = Run(
        tmp_path,
        """
      <Sequence>
        <Script code="sum := 0"/>
        <LoopInt queue="1;2;3" value="{v}"><Script code="sum += v"/></LoopInt>
      </Sequence>""",
    )
    assert [run.tick() for _ in range(4)] == [R, R, R, S]
    assert run["sum"] == 6


def test_loop_string_reads_a_list_from_the_blackboard_and_fails_with_the_child(tmp_path):
    run = Run(
        tmp_path,
        """
      <LoopString queue="{names}" value="{name}" if_empty="FAILURE">
        <ScriptCondition code="name != 'b'"/>
      </LoopString>""",
        validate=False,
    )
    run.built.blackboard.set("/names", ["a", "b", "c"])
    assert [run.tick(), run.tick()] == [R, F]


def test_loop_bool_and_double_convert_their_literals(tmp_path):
    run = Run(
        tmp_path,
        """
      <Sequence>
        <Script code="t := 0; d := 0"/>
        <LoopBool queue="true;false;true" value="{b}"><Script code="t += b ? 1 : 0"/></LoopBool>
        <LoopDouble queue="0.5;0.25" value="{x}"><Script code="d += x"/></LoopDouble>
      </Sequence>""",
    )
    run.tick(6)
    assert run["t"] == 2 and run["d"] == 0.75


def test_skip_unless_updated_and_wait_value_update(tmp_path):
    run = Run(
        tmp_path,
        """
      <Sequence>
        <SkipUnlessUpdated entry="k"><Script code="n += 1"/></SkipUnlessUpdated>
        <WaitValueUpdate entry="k"><Script code="w += 1"/></WaitValueUpdate>
      </Sequence>""",
        validate=False,
    )
    for key, value in (("n", 0), ("w", 0), ("k", 1)):
        run.built.blackboard.set("/" + key, value)
    assert run.tick() == S and (run["n"], run["w"]) == (1, 1)
    assert run.tick() == R and (run["n"], run["w"]) == (1, 1)  # skipped, then waiting
    run.built.blackboard.set("/k", 2)
    assert run.tick() == S and run["w"] == 2


@pytest.mark.parametrize("n", [2, 3, 4, 5, 6])
def test_every_switch_size_takes_n_cases_and_a_default(tmp_path, n):
    cases = " ".join(f'case_{k}="{k}"' for k in range(1, n + 1))
    kids = "".join(f'<Script code="r := {k}"/>' for k in range(1, n + 2))
    run = Run(tmp_path, f'<Switch{n} variable="{n}" {cases}>{kids}</Switch{n}>')
    assert run.tick() == S and run["r"] == n
    with pytest.raises(UserError, match=f"Switch{n} takes exactly {n + 1} children, has {n}"):
        Run(tmp_path, f'<Switch{n} variable="1" {cases}>{kids[: kids.rindex("<Script")]}</Switch{n}>')


def test_scripts_in_a_subtree_use_its_scope_and_at_names_the_root(tmp_path):
    doc = load_xml_text(
        tmp_path,
        """
      <BehaviorTree ID="Main">
        <Sequence>
          <Script code="outer := 1"/>
          <SubTree ID="Inner" seen="{outer}"/>
        </Sequence>
      </BehaviorTree>
      <BehaviorTree ID="Inner">
        <Script code="seen += 10; local := 5; @total := seen + local"/>
      </BehaviorTree>""",
    )
    built = build_tree(doc, make_catalog(), TEST_SKILLS, clock_context(seed=0)[0])
    built.tree.tick()
    bb = built.blackboard
    assert (bb.get("/outer"), bb.get("/total")) == (11, 16)  # seen is remapped to the caller's outer
    assert "/local" not in bb and any(k.endswith("/local") for k in bb.keys())
