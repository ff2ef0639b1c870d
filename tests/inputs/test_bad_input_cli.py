"""Misused commands: exit 2 and one line on stderr, nothing written, never a traceback."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from capermoma_bt.cli import INTERNAL_ERROR, main

REPO = Path(__file__).resolve().parents[2]
DEMO = str(REPO / "trees" / "demo.xml")
CAPERMOMA = str(Path(sys.executable).parent / "capermoma")
#: A folder nobody can create anything in, not even root.
UNWRITABLE = "/proc/capermoma-out"


def run(argv: list[str], capsys) -> tuple[int, str, str]:
    try:
        code = main(argv)
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def one_line_error(argv: list[str], capsys, *expected: str) -> str:
    code, out, err = run(argv, capsys)
    assert code == 2, (code, out, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("capermoma"), lines[0]
    assert "Traceback" not in err + out
    for text in expected:
        assert text in lines[0], lines[0]
    return lines[0]


@pytest.fixture(autouse=True)
def _in_tmp(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # relative default outputs (runs/, results/) land here


@pytest.mark.parametrize(
    "argv",
    [
        ["run", DEMO, "--seed", "-1"],
        ["demo", "--standin", "--seed", "-1"],
        ["bench", "exp1", "--seed", "-1"],
        ["world", "show", "scenario2", "--png", "x.png", "--seed", "-1"],
        ["reachability", "build", "--seed", "-1"],
        ["run", DEMO, "--seed", "4294967296"],
        ["run", DEMO, "--seed", "1.5"],
    ],
)
def test_a_negative_or_oversized_seed_is_refused(capsys, argv):
    one_line_error(argv, capsys, "argument --seed: a seed is a whole number in 0..4294967295")


@pytest.mark.parametrize(
    "argv,flag",
    [
        (["run", DEMO, "--tick-rate", "nan"], "--tick-rate"),
        (["run", DEMO, "--tick-rate", "0"], "--tick-rate"),
        (["run", DEMO, "--max-sim-time", "inf"], "--max-sim-time"),
        (["run", DEMO, "--max-sim-time", "-5"], "--max-sim-time"),
        (["run", DEMO, "--speed", "nan"], "--speed"),
        (["run", DEMO, "--speed", "-1"], "--speed"),
        (["run", DEMO, "--world", "scenario2", "--pose", "-1"], "--pose"),
        (["bench", "exp1", "--workers", "0"], "--workers"),
        (["bench", "exp1", "--trials", "0"], "--trials"),
        (["bench", "exp1", "--wall-budget", "nan"], "--wall-budget"),
        (["bench", "exp1", "--sim-budget", "-1"], "--sim-budget"),
        (["world", "show", "scenario2", "--png", "x.png", "--pose", "-2"], "--pose"),
        (["reachability", "build", "--samples", "-5"], "--samples"),
        (["replay", "x.jsonl", "--speed", "inf"], "--speed"),
    ],
)
def test_non_finite_and_out_of_range_numbers_are_refused(capsys, argv, flag):
    one_line_error(argv, capsys, f"argument {flag}: must be a")


@pytest.mark.parametrize(
    "argv",
    [
        ["run", DEMO, "--out", "{file}"],
        ["demo", "--standin", "--out", "{file}"],
        ["bench", "exp1", "--out", "{file}"],
        ["tree", "convert", DEMO, "{file}/x.yaml"],
        ["report", ".", "--out", "{dir}"],
        ["world", "show", "scenario2", "--png", "{dir}"],
        ["run", DEMO, "--log", "{dir}"],
        ["tree", "export-groot", "{dir}/"],
        ["report", ".", "--results-md", "{dir}"],
    ],
)
def test_out_pointing_at_a_file_or_folder_of_the_wrong_kind_is_refused(tmp_path, capsys, argv):
    (tmp_path / "afile").write_text("keep me")
    (tmp_path / "adir.xml").mkdir()
    argv = [a.replace("{file}", str(tmp_path / "afile")).replace("{dir}", str(tmp_path / "adir.xml")) for a in argv]
    if argv[-1].endswith("/"):
        argv[-1] = argv[-1].rstrip("/")
    one_line_error(argv, capsys)
    assert (tmp_path / "afile").read_text() == "keep me"
    assert not (tmp_path / "runs").exists() and not (tmp_path / "results").exists()


@pytest.mark.parametrize(
    "argv",
    [
        ["run", DEMO, "--out", UNWRITABLE],
        ["bench", "exp1", "--out", UNWRITABLE],
        ["tree", "convert", DEMO, UNWRITABLE + "/x.yaml"],
        ["report", ".", "--out", UNWRITABLE + "/REPORT.md"],
        ["world", "show", "scenario2", "--png", UNWRITABLE + "/w.png"],
        ["reachability", "build", "--out", UNWRITABLE + "/m.npz"],
    ],
)
def test_out_in_an_unwritable_folder_is_refused_before_anything_runs(capsys, argv):
    one_line_error(argv, capsys, "cannot write in '/proc'")


def test_report_on_a_missing_folder(capsys, tmp_path):
    one_line_error(["report", str(tmp_path / "nope")], capsys, "no such folder")


@pytest.mark.parametrize(
    "bad",
    [
        ["--tick-rate", "nan"],
        ["--max-sim-time", "inf"],
        ["--seed", "-1"],
        ["--out", "/proc/x"],
        ["--world", "nowhere"],
        ["--speed", "-2"],
    ],
)
def test_a_run_with_bad_arguments_does_not_overwrite_an_earlier_tick_log(tmp_path, capsys, bad):
    log = tmp_path / "run.ticklog.jsonl"
    log.write_text("the earlier run's log\n")
    code, _, err = run(["run", DEMO, "--log", str(log), "--viz", "none", *bad], capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1, err
    assert log.read_text() == "the earlier run's log\n"


def test_world_check_on_a_folder_an_unreadable_file_and_a_tree_file(tmp_path, capsys):
    code, out, err = run(["world", "check", str(tmp_path)], capsys)
    assert code == 2 and "is a directory, not a world file" in out and "Traceback" not in err
    code, out, _ = run(["world", "check", "/proc/self/mem"], capsys)
    assert code == 2 and "cannot be read" in out
    code, out, _ = run(["world", "check", DEMO], capsys)
    assert code == 2 and "a world file is YAML, and this is XML" in out
    code, out, _ = run(["world", "check", str(REPO / "trees" / "demo.yaml")], capsys)
    assert code == 2 and "this is a tree file, not a world file" in out


@pytest.mark.parametrize(
    "data",
    [
        os.urandom(2000),
        b"\x00" * 100,
        b"{}\n",
        b'{"type": "header", "format": 1, "nodes": 5}\n',
        b'{"type": "header", "format": 1}\n{"type": "tick"}\n',
        b"[" * 100_000 + b"]" * 100_000 + b"\n",
        b'{"type":"header","format":NaN}\n',
    ],
)
def test_replay_on_garbage_is_one_line(tmp_path, capsys, data):
    log = tmp_path / "garbage.jsonl"
    log.write_bytes(data)
    one_line_error(["replay", str(log), "--viz", "changes"], capsys, str(log))


def test_replay_of_a_real_log_still_works(tmp_path, capsys):
    log = tmp_path / "demo.jsonl"
    code, _, err = run(["run", DEMO, "--log", str(log), "--viz", "none"], capsys)
    assert code == 0, err
    code, out, err = run(["replay", str(log), "--viz", "changes"], capsys)
    assert code == 0 and "SUCCESS after" in out, err


@pytest.mark.parametrize("command", ["validate", "show"])
def test_a_closed_pipe_ends_quietly(tmp_path, command):
    big = tmp_path / "wide.xml"
    children = "".join(f'<Lgo message="step {i}"/>\n' for i in range(3000))  # 3000 unknown nodes: 3000 lines
    big.write_text(f'<root BTCPP_format="4"><BehaviorTree ID="M"><Sequence>{children}</Sequence></BehaviorTree></root>')
    read_end, write_end = os.pipe()
    os.close(read_end)  # what `| head` has done by the time the output comes
    try:
        proc = subprocess.run(
            [CAPERMOMA, "tree", command, str(big)], stdout=write_end, stderr=subprocess.PIPE, timeout=120
        )
    finally:
        os.close(write_end)
    assert proc.stderr.decode() == "" or proc.stderr.decode().startswith(f"{big}: 3000 problems")
    assert "Traceback" not in proc.stderr.decode() and "BrokenPipe" not in proc.stderr.decode()
    assert proc.returncode == 1


@pytest.mark.parametrize(
    "value,expected",
    [
        (",,", "name 1 is empty"),
        ("capermoma-bt-core-skills,", "name 2 is empty"),
        ("capermoma-bt-core-skils", "did you mean 'capermoma-bt-core-skills'?"),
        ("nothing-like-it", "is not an installed plugin distribution"),
    ],
)
def test_bad_capermoma_plugins_is_one_line(capsys, monkeypatch, value, expected):
    monkeypatch.setenv("CAPERMOMA_PLUGINS", value)
    one_line_error(["plugins", "list"], capsys, "CAPERMOMA_PLUGINS", expected)
    one_line_error(["run", DEMO, "--viz", "none"], capsys, expected)


def test_an_empty_plugins_flag_is_refused(capsys):
    one_line_error(["--plugins", "", "plugins", "list"], capsys, "argument --plugins: an empty list")


def test_unknown_detector_and_flags_needing_a_world(capsys):
    one_line_error(
        ["run", DEMO, "--world", "scenario2", "--detector", "yolo"],
        capsys,
        "--detector 'yolo': no installed detector plugin has that name",
    )
    one_line_error(["run", DEMO, "--object", "mustard_bottle"], capsys, "--object needs --world")
    one_line_error(
        ["run", DEMO, "--world", "scenario2", "--log", "x.jsonl"], capsys, "--log is for runs on the stand-in"
    )


def test_ray_address_without_the_ray_backend_is_refused(capsys):
    one_line_error(["bench", "exp1", "--ray-address", "ray://head:10001"], capsys, "needs --backend ray")


def test_argparse_errors_are_one_line_with_the_help_to_read(capsys):
    line = one_line_error(["bench", "exp9"], capsys, "argument campaign: invalid choice")
    assert line.endswith("; see 'capermoma bench --help'")
    one_line_error(["tree", "validate"], capsys, "the following arguments are required: FILE")
    one_line_error(["run", DEMO, "--bogus"], capsys, "unrecognized arguments: --bogus")


def test_a_bug_is_one_line_with_exit_70_and_a_traceback_only_with_debug(capsys, monkeypatch):
    import capermoma_bt.app.cli_tree as cli_tree

    def boom(args):
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(cli_tree, "_validate", boom)
    monkeypatch.setattr("capermoma_bt.cli.build_parser", _parser_with(cli_tree, boom))
    code, _, err = run(["tree", "validate", DEMO], capsys)
    assert code == INTERNAL_ERROR
    assert err.strip() == (
        "capermoma: error: internal error ZeroDivisionError: a bug; rerun with --debug for the traceback and report it"
    )
    with pytest.raises(ZeroDivisionError):
        main(["--debug", "tree", "validate", DEMO])


def _parser_with(cli_tree, func):
    from capermoma_bt import cli

    original = cli.build_parser

    def build(command=None):
        parser = original(command)
        parser._subparsers._group_actions[0].choices["tree"]._subparsers._group_actions[0].choices[
            "validate"
        ].set_defaults(func=func)
        return parser

    return build


def test_file_names_that_are_not_utf8_do_not_crash_messages(tmp_path, capsys):
    name = os.fsdecode(b"bad\xff.xml")
    code, out, err = run(["tree", "validate", str(tmp_path / name)], capsys)
    assert code == 2 and "no such file" in out + err
