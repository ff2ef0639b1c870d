"""The runner, the tick log, replay, the views, hooks, and `capermoma run/demo/replay` exit codes."""

from __future__ import annotations

import io
import json

import pytest
from rich.console import Console
from runtime_helpers import TEST_SKILLS, load_xml_text, make_catalog, write_tree

from capermoma_bt import cli
from capermoma_bt.framework import registry
from capermoma_bt.framework.hookspecs import hookimpl
from capermoma_bt.framework.replay import replay
from capermoma_bt.framework.runner import run_tree
from capermoma_bt.framework.ticklog import read_tick_log
from capermoma_bt.testing import clock_context

PATROL = """
  <BehaviorTree ID="Main"><Sequence name="Root">
    <Cloud points="{cloud}" counter="{n}"/>
    <Fallback name="Try">
      <Boom/>
      <Timeout msec="300"><Slow name="Work"/></Timeout>
      <Emit value="2" out="{x}"/>
    </Fallback>
  </Sequence></BehaviorTree>"""


def _console() -> tuple[Console, io.StringIO]:
    buf = io.StringIO()
    return Console(file=buf, width=120, no_color=True, force_terminal=False), buf


def _run(tmp_path, body=PATROL, **kw):
    doc = load_xml_text(tmp_path, body)
    ctx, clock = clock_context(seed=0)
    console, buf = _console()
    kw.setdefault("viz", "changes")
    result = run_tree(
        doc,
        ctx,
        clock,
        catalog=make_catalog(),
        skills=TEST_SKILLS,
        log_path=tmp_path / "run.jsonl",
        console=console,
        seed=3,
        hooks=registry.plugin_manager(),
        **kw,
    )
    return result, buf.getvalue()


def test_run_result_and_tick_log_contents(tmp_path):
    result, _ = _run(tmp_path, watch=("x",))
    assert result.outcome == "SUCCESS" and result.exit_code == 0
    # tick 1 at t=0: Boom fails, Work starts; Timeout at 0.3 s fails (tick 4), Emit succeeds
    assert result.ticks == 4 and result.sim_time == pytest.approx(0.3)
    assert [r[2] for r in result.running_by_tick] == [("Root/Try/Timeout/Work",)] * 3 + [()]
    assert result.sim_time_by_skill == {"Slow": pytest.approx(0.3)}
    assert set(result.compute_time_by_skill) >= {"Cloud", "Boom", "Slow", "Emit"}
    assert all(v >= 0 for v in result.compute_time_by_node.values())
    reasons = [(f["node"], f["reason"]) for f in result.failures]
    assert reasons == [
        ("Root/Try/Boom", "step() raised RuntimeError: boom in step"),
        ("Root/Try/Timeout", "timeout: child still running after 0.3 s of sim time"),
    ]

    log = read_tick_log(tmp_path / "run.jsonl")
    assert log.header["seed"] == 3 and log.header["main_tree"] == "Main"
    assert log.header["tree_file"].endswith("t.xml") and log.header["watch"] == ["x"]
    assert [n["path"] for n in log.header["nodes"]] == [
        "Root",
        "Root/Cloud",
        "Root/Try",
        "Root/Try/Boom",
        "Root/Try/Timeout",
        "Root/Try/Timeout/Work",
        "Root/Try/Emit",
    ]
    first = log.ticks[0]
    assert (first["tick"], first["sim_time"], first["root"]) == (1, 0.0, "RUNNING")
    assert {"node": "Root/Cloud", "from": "INVALID", "to": "SUCCESS"} in first["changes"]
    assert {"node": "Root/Try/Boom", "from": "INVALID", "to": "FAILURE"} in first["changes"]
    writes = {w["key"]: w for w in first["writes"]}
    assert writes["/cloud"] == {
        "node": "Root/Cloud",
        "port": "points",
        "key": "/cloud",
        "value": {"shape": [5, 3], "dtype": "float32"},
    }
    assert writes["/n"]["value"] == 1
    assert "Traceback" in first["failures"][0]["exception"]
    assert first["running"] == ["Root/Try/Timeout/Work"]
    last = log.ticks[-1]
    assert last["sim_time"] == pytest.approx(0.3)
    assert {"node": "Root/Try/Timeout/Work", "from": "RUNNING", "to": "INVALID"} in last["changes"]
    assert {"node": "Root/Try/Emit", "from": "INVALID", "to": "SUCCESS"} in last["changes"]
    assert log.end["outcome"] == "SUCCESS" and log.end["ticks"] == 4
    assert set(log.end["compute_time_by_skill"]) <= {"Cloud", "Boom", "Slow", "Emit"}
    for line in (tmp_path / "run.jsonl").read_text().splitlines():
        json.loads(line)  # every line is strict JSON


def test_changes_view_output(tmp_path):
    _, out = _run(tmp_path, watch=("x",))
    lines = out.splitlines()
    assert lines[0] == "running " + str(tmp_path / "t.xml") + " (seed 3, 10.0 Hz)"
    assert "[    0.00 s #    1] ✓ Root/Cloud  INVALID -> SUCCESS" in lines
    assert "[    0.30 s #    4] ○ Root/Try/Timeout/Work  RUNNING -> halted" in lines
    assert any("reason: Root/Try/Boom: step() raised RuntimeError: boom in step" in line for line in lines)
    assert "[    0.30 s #    4]   /x = 2" in lines
    assert lines[-1] == "SUCCESS after 4 ticks, 0.30 s sim time, " + lines[-1].split(", ")[-1]
    assert "\x1b[" not in out  # no colour codes when not a terminal


def test_budget_spent_halts_the_tree_and_times_out(tmp_path):
    body = '<BehaviorTree ID="Main"><Forever name="F"/></BehaviorTree>'
    result, _ = _run(tmp_path, body, max_sim_time=1.0)
    assert result.outcome == "TIMEOUT" and result.exit_code == 1
    assert result.ticks == 11 and result.sim_time == pytest.approx(1.0)
    log = read_tick_log(tmp_path / "run.jsonl")
    assert log.end["halted"] == [{"node": "F", "from": "RUNNING", "to": "INVALID"}]


def test_a_wall_clock_guard_ends_the_run_as_a_timeout_and_changes_no_plan(tmp_path):
    # a Fallback must not route around it: what runs next may not depend on the machine's load
    body = '<BehaviorTree ID="Main"><Fallback name="Try"><Boom where="guard"/><Emit value="2" out="{x}"/></Fallback></BehaviorTree>'
    result, _ = _run(tmp_path, body)
    assert (result.outcome, result.exit_code, result.ticks) == ("TIMEOUT", 1, 1)
    assert result.wall_guard == "timeout: wall-clock guard: planning ran past 10 x its budget"
    log = read_tick_log(tmp_path / "run.jsonl")
    assert log.end["wall_guard"] == result.wall_guard
    assert not any(c["node"] == "Try/Emit" for t in log.ticks for c in t["changes"])
    assert [f["reason"] for f in result.failures] == [result.wall_guard]


def test_root_failure_is_exit_code_one(tmp_path):
    result, _ = _run(tmp_path, '<BehaviorTree ID="Main"><Boom where="start"/></BehaviorTree>')
    assert (result.outcome, result.exit_code, result.ticks) == ("FAILURE", 1, 1)


def test_hooks_observe_start_ticks_and_end(tmp_path):
    seen: list[tuple] = []

    class Observer:
        @hookimpl
        def capermoma_run_start(self, tree, doc, context):
            seen.append(("start", doc.main.id))

        @hookimpl
        def capermoma_tick(self, tree, tick, sim_time, changes):
            seen.append(("tick", tick, round(sim_time, 3), len(changes)))

        @hookimpl
        def capermoma_run_end(self, tree, result):
            seen.append(("end", result.outcome))

    pm = registry.plugin_manager()
    observer = Observer()
    pm.register(observer)
    doc = load_xml_text(tmp_path, '<BehaviorTree ID="Main"><Timeout msec="150"><Forever/></Timeout></BehaviorTree>')
    ctx, clock = clock_context(seed=0)
    run_tree(doc, ctx, clock, catalog=make_catalog(), skills=TEST_SKILLS, viz="none", hooks=pm)
    pm.unregister(observer)
    assert seen == [
        ("start", "Main"),
        ("tick", 1, 0.0, 2),
        ("tick", 2, 0.1, 0),
        ("tick", 3, 0.2, 2),
        ("end", "FAILURE"),
    ]


def test_replay_shows_what_the_run_showed(tmp_path):
    _, run_out = _run(tmp_path, watch=("x",))
    console, buf = _console()
    log = replay(tmp_path / "run.jsonl", viz="changes", console=console)
    assert log.end["outcome"] == "SUCCESS"
    strip = lambda text: [line for line in text.splitlines() if "wall time" not in line]  # noqa: E731
    assert strip(buf.getvalue()) == strip(run_out)


def test_live_view_renders_tree_header_watch_and_failure(tmp_path):
    _run(tmp_path, watch=("x", "n"))
    console, buf = _console()
    replay(tmp_path / "run.jsonl", viz="live", console=console)
    out = buf.getvalue()
    assert "sim    0.30 s   tick     4" in out and "SUCCESS" in out
    # the final frame: Fallback resumed past Boom (py_trees resets it), Timeout failed, Emit succeeded
    assert "✓ Root" in out and "○ Boom" in out and "✗ Timeout" in out and "✓ Emit" in out
    assert "○ Work  Slow" in out  # halted, shown INVALID, with its node ID
    assert "/x" in out and "2" in out and "/n" in out
    assert "last failure: Root/Try/Timeout: timeout" in out


def test_broken_tick_log_is_a_user_error(tmp_path):
    bad = tmp_path / "bad.jsonl"
    bad.write_text('{"type": "tick"}\n')
    assert cli.main(["replay", str(bad), "--viz", "changes"]) == 2
    bad.write_text("not json\n")
    assert cli.main(["replay", str(bad)]) == 2


# ---- the command line -----------------------------------------------------------------------------


def test_cli_run_demo_xml_succeeds_and_replays(tmp_path, capsys):
    log = tmp_path / "demo.jsonl"
    assert cli.main(["run", "trees/demo.xml", "--viz", "changes", "--log", str(log)]) == 0
    out = capsys.readouterr().out
    assert "SUCCESS after" in out and f"tick log: {log}" in out
    assert "reason: Demo/Leg2/DriveOrRecover/Timeout: timeout" in out  # the demo's recovery happens
    assert cli.main(["replay", str(log), "--viz", "changes"]) == 0
    assert "SUCCESS after" in capsys.readouterr().out


def test_cli_run_yaml_twin_gives_the_same_log(tmp_path):
    a, b = tmp_path / "a.jsonl", tmp_path / "b.jsonl"
    assert cli.main(["run", "trees/demo.xml", "--viz", "none", "--log", str(a)]) == 0
    assert cli.main(["run", "trees/demo.yaml", "--viz", "none", "--log", str(b)]) == 0
    la, lb = read_tick_log(a), read_tick_log(b)

    def strip(ticks):
        return [{k: v for k, v in t.items() if k not in ("wall_time", "compute_s")} for t in ticks]

    assert strip(la.ticks) == strip(lb.ticks)
    assert [{k: v for k, v in n.items() if k != "location"} for n in la.header["nodes"]] == [
        {k: v for k, v in n.items() if k != "location"} for n in lb.header["nodes"]
    ]


def test_cli_exit_codes(tmp_path, capsys):
    failing = write_tree(tmp_path, '<BehaviorTree ID="Main"><MoveJoints targets="no_such_joint=1"/></BehaviorTree>')
    assert cli.main(["run", str(failing), "--viz", "none", "--out", str(tmp_path)]) == 1
    unknown = write_tree(tmp_path, '<BehaviorTree ID="Main"><MoveBasee x="1" y="1"/></BehaviorTree>', "u.xml")
    assert cli.main(["run", str(unknown), "--viz", "none", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "u.xml:2:" in err and "MoveBasee" in err and "Traceback" not in err
    assert cli.main(["run", str(tmp_path / "missing.xml")]) == 2
    assert cli.main(["run", "trees/demo.xml", "--world", "no_such_world", "--viz", "none"]) == 2
    assert "no_such_world" in capsys.readouterr().err
    timeout = write_tree(tmp_path, '<BehaviorTree ID="Main"><Wait seconds="100"/></BehaviorTree>', "w.xml")
    assert cli.main(["run", str(timeout), "--viz", "none", "--max-sim-time", "1", "--out", str(tmp_path)]) == 1


def test_cli_demo_writes_a_log_and_says_where(tmp_path, capsys):
    assert cli.main(["demo", "--standin", "--viz", "changes", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    logs = list(tmp_path.glob("demo-seed0-*.ticklog.jsonl"))
    assert len(logs) == 1 and f"tick log: {logs[0]}" in out
    assert "/mode = patrol" in out  # the demo watches mode


def test_changes_view_honours_no_color(monkeypatch):
    from capermoma_bt.framework.viz import ChangesView

    monkeypatch.setenv("NO_COLOR", "1")
    assert ChangesView().console.no_color


def test_live_view_collapses_idle_subtrees_when_the_tree_is_tall(tmp_path):
    from capermoma_bt.framework.viz import render_tree

    nodes = [
        {"path": "R", "label": "R", "id": "Sequence", "kind": "Control", "parent": None},
        {"path": "R/A", "label": "A", "id": "SubTree", "kind": "SubTree", "parent": "R"},
        {"path": "R/A/x", "label": "x", "id": "Emit", "kind": "Action", "parent": "R/A"},
        {"path": "R/B", "label": "B", "id": "SubTree", "kind": "SubTree", "parent": "R"},
        {"path": "R/B/y", "label": "y", "id": "Emit", "kind": "Action", "parent": "R/B"},
    ]
    status = {"R": "RUNNING", "R/A": "SUCCESS", "R/A/x": "SUCCESS", "R/B": "RUNNING", "R/B/y": "RUNNING"}
    console, buf = _console()
    console.print(render_tree(nodes, status, collapse=True))
    out = buf.getvalue()
    assert "✓ A  SubTree  (+1)" in out and "✓ x" not in out
    assert "⟳ y  Emit  ◀ running" in out


def test_a_control_node_error_ends_the_run_with_error(tmp_path):
    body = """<BehaviorTree ID="Main"><Sequence>
        <SetBlackboard output_key="n" value="5"/>
        <Parallel success_count="{n}"><Forever/><Forever/></Parallel>
      </Sequence></BehaviorTree>"""
    result, _ = _run(tmp_path, body)
    assert (result.outcome, result.exit_code) == ("ERROR", 1)
    assert "tree error: ValueError: Parallel 'Parallel': success_count 5" in result.failures[0]["reason"]
