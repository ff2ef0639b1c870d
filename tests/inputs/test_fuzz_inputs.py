"""Property-based fuzzing (Hypothesis) of every input path: tree files, world files, the command line.

Each test draws mutants of our own files (see ``fuzzing.py``) or argument vectors, with a fixed
seed (``derandomize``) and a small budget so that the suite stays under a minute; set
``CAPERMOMA_FUZZ_EXAMPLES=N`` to draw N examples per test instead (``scripts/fuzz_inputs.py``
runs a bigger campaign and counts the findings). The property everywhere: accepted and really
good, or a clean exit 2 with one line per problem; no other exception; no case over 10 s.
"""

from __future__ import annotations

import math
import os
import random
import time
from pathlib import Path

import fuzzing
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

EXAMPLES = int(os.environ.get("CAPERMOMA_FUZZ_EXAMPLES", "0"))


def _settings(default: int) -> settings:
    return settings(
        max_examples=EXAMPLES or default,
        derandomize=True,
        deadline=None,
        database=None,
        suppress_health_check=list(HealthCheck),
        print_blob=True,
    )


@pytest.fixture(scope="module")
def tree_oracle():
    import gc

    oracle = fuzzing.TreeOracle()  # its skill context holds ~2 GB of services: let them go after the module
    yield oracle
    del oracle
    gc.collect()


@pytest.fixture(scope="module")
def world_oracle():
    oracle = fuzzing.WorldOracle()
    yield oracle
    oracle.close()


@pytest.fixture(scope="module")
def work(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("fuzz")


@_settings(300)
@given(rnd=st.randoms(use_true_random=False), seed=st.sampled_from(fuzzing.TREE_SEEDS))
def test_tree_mutants_are_accepted_and_sound_or_refused_cleanly(tree_oracle, work, rnd, seed):
    mutant = fuzzing.mutate(rnd, seed)
    path = work / f"mutant{seed.suffix}"
    path.write_bytes(mutant.data)
    try:
        fuzzing.timed(lambda: tree_oracle.check_file(path, work))
    except AssertionError as err:
        raise AssertionError(f"{seed.name} with {mutant.edits}: {err}") from err


@_settings(150)
@given(rnd=st.randoms(use_true_random=False), seed=st.sampled_from(fuzzing.WORLD_SEEDS))
def test_world_mutants_are_accepted_and_sound_or_refused_cleanly(world_oracle, work, rnd, seed):
    mutant = fuzzing.mutate(rnd, seed)
    path = work / "mutant.yaml"
    path.write_bytes(mutant.data)
    try:
        fuzzing.timed(lambda: world_oracle.check_file(path))
    except AssertionError as err:
        raise AssertionError(f"{seed.name} with {mutant.edits}: {err}") from err


# ---------------------------------------------------------------------------------- the command line

NUMBERS = ["0", "1", "2", "-1", "0.5", "nan", "inf", "-inf", "1e309", "4294967296", "abc", "", "1_0", "0x10", "7"]
PATHS = [
    "{tree}",
    "{yaml_tree}",
    "{bad_tree}",
    "{world}",
    "{bad_world}",
    "{dir}",
    "{file}",
    "{log}",
    "{garbage}",
    "/proc/x",
    "/proc/x/y.png",
    "missing.xml",
    "out.png",
    "out.yaml",
    "out.xml",
    "out.npz",
    "runs",
    "",
    "{dir}/new/out.yaml",
    "scenario2",
    "nowhere",
    "demo",
]
NAMES = [
    "scenario2",
    "nowhere",
    "apple",
    "mustard_bottle",
    "oracle",
    "color",
    "yolo",
    "exp1",
    "live",
    "none",
    "changes",
    "x,y",
    ",,",
    "capermoma-bt-core-skills",
    "capermoma_bt.detectors",
    "local",
    "ray",
]
ANY = NUMBERS + PATHS + NAMES

RUN_FLAGS = {
    "--viz": ["live", "changes", "none", "bogus"],
    "--watch": NAMES,
    "--speed": NUMBERS,
    "--log": PATHS,
    "--out": PATHS,
    "--seed": NUMBERS,
    "--max-sim-time": NUMBERS,
    "--tick-rate": NUMBERS,
    "--world": ["scenario2", "nowhere", "{world}", "{bad_world}"],
    "--gui": None,
    "--pose": NUMBERS,
    "--object": NAMES,
    "--detector": NAMES,
}
COMMANDS: dict[tuple[str, ...], tuple[list[list[str]], dict[str, list[str] | None]]] = {
    ("run",): ([PATHS], RUN_FLAGS),
    ("demo",): ([], {**RUN_FLAGS, "--standin": None}),
    ("replay",): (
        [["{log}", "{garbage}", "{file}", "{dir}", "missing.jsonl"]],
        {"--viz": ["changes", "none", "bogus"], "--speed": NUMBERS, "--watch": NAMES},
    ),
    ("tree", "validate"): ([PATHS], {"--json": None, "--external-key": NAMES}),
    ("tree", "convert"): ([PATHS, PATHS], {}),
    ("tree", "show"): ([PATHS], {"--json": None, "--dot": PATHS}),
    ("tree", "export-groot"): ([PATHS], {}),
    ("tree",): ([], {}),
    ("plugins", "list"): ([], {"--json": None, "--group": NAMES}),
    ("world", "check"): ([PATHS], {}),
    ("world", "show"): ([PATHS], {"--png": PATHS, "--pose": NUMBERS, "--seed": NUMBERS, "--object": NAMES}),
    ("world", "list"): ([], {}),
    ("robot", "urdf"): ([], {}),
    ("reachability", "build"): ([], {"--samples": NUMBERS, "--seed": NUMBERS, "--out": PATHS}),
    ("reachability", "info"): ([["{file}", "{dir}", "missing.npz", "{garbage}"]], {}),
    ("bench",): (
        [["exp1", "exp2", "exp3", "random", "perceive", "nope"]],
        {
            "--trials": NUMBERS,
            "--workers": NUMBERS,
            "--backend": ["local", "ray", "x"],
            "--out": PATHS,
            "--resume": None,
            "--seed": NUMBERS,
            "--wall-budget": NUMBERS,
            "--sim-budget": NUMBERS,
            "--detector": NAMES,
            "--no-progress": None,
            "--no-report": None,
        },
    ),
    ("report",): ([PATHS], {"--out": PATHS, "--results-md": PATHS}),
}
#: Commands whose output lists every problem on stdout (exit 2 then needs no line on stderr).
CHECKERS = {("tree", "validate"), ("world", "check"), ("tree",)}


@st.composite
def argv_vectors(draw) -> tuple[tuple[str, ...], list[str]]:
    command = draw(st.sampled_from(sorted(COMMANDS)))
    positionals, flags = COMMANDS[command]
    argv = list(command)
    if draw(st.booleans()) and draw(st.integers(0, 9)) == 0:
        argv = ["--plugins", draw(st.sampled_from(NAMES))] + argv
    for choices in positionals:
        if draw(st.integers(0, 9)):  # now and then a required argument is missing
            argv.append(draw(st.sampled_from(choices)))
    for flag in draw(st.lists(st.sampled_from(sorted(flags) or ["--bogus"]), max_size=4)):
        values = flags.get(flag, ANY)
        argv.append(flag)
        if values is not None:
            argv.append(draw(st.sampled_from(values if draw(st.integers(0, 5)) else ANY)))
    if draw(st.integers(0, 14)) == 0:
        argv.insert(draw(st.integers(0, len(argv))), draw(st.sampled_from(ANY + ["--bogus", "-x"])))
    return command, argv


class _Reached(BaseException):  # not an Exception: the command line's last-resort handler must not catch it
    """A stand-in for the work a command does once its arguments are good (a trial, a campaign...)."""


def _finite(value) -> bool:
    return value is None or (isinstance(value, (int, float)) and math.isfinite(value))


def _stub(name: str):
    def stand_in(*args, **kwargs):
        for key in ("tick_rate_hz", "max_sim_time", "speed", "seed", "workers", "wall_budget_s", "pose"):
            if key in kwargs:
                value = kwargs[key]
                assert _finite(value), f"{name} was called with {key}={value!r}"
                if key in ("tick_rate_hz", "max_sim_time", "workers"):
                    assert value > 0, f"{name} was called with {key}={value!r}"
                if key in ("seed", "pose", "speed") and value is not None:
                    assert value >= 0, f"{name} was called with {key}={value!r}"
        raise _Reached(name)

    return stand_in


STUBS = [
    "capermoma_bt.framework.runner.run_tree",
    "capermoma_bt.experiments.trial.run_trial",
    "capermoma_bt.experiments.trial.run_spec",
    "capermoma_bt.experiments.campaign.run_campaign",
    "capermoma_bt.experiments.report.write_report",
    "capermoma_bt.experiments.report.write_results_md",
    "capermoma_bt.sim.draw.draw_world",
    "capermoma_bt.reachability.store.build_and_save",
    "capermoma_bt.reachability.store.default_map",
    "capermoma_bt.app.cli_tree.write_graph",
]


def _repo_files() -> dict[Path, bytes]:
    return {
        path: path.read_bytes()
        for folder in ("trees", "sim_worlds", "docs")
        for path in sorted((fuzzing.REPO / folder).rglob("*"))
        if path.is_file()
    }


@pytest.fixture(scope="module")
def files(work) -> dict[str, str]:
    """The files the command lines name: copies of ours (a command may write over what it is given)."""
    import shutil

    rng = random.Random(5)
    before = _repo_files()
    tree, yaml_tree, world = work / "demo.xml", work / "demo.yaml", work / "scenario1.yaml"
    shutil.copy(fuzzing.REPO / "trees" / "demo.xml", tree)
    shutil.copy(fuzzing.REPO / "trees" / "demo.yaml", yaml_tree)
    shutil.copy(fuzzing.WORLD_SEEDS[0], world)
    (work / "dir").mkdir()
    (work / "file").write_text("not anything of ours\n")
    (work / "garbage.jsonl").write_bytes(bytes(rng.randrange(256) for _ in range(3000)))
    bad_tree = work / "bad.xml"
    bad_tree.write_bytes(fuzzing.mutate(rng, fuzzing.REPO / "trees" / "demo.xml", edits=2).data)
    bad_world = work / "bad_world.yaml"
    bad_world.write_bytes(fuzzing.mutate(rng, fuzzing.WORLD_SEEDS[1], edits=2).data)
    from capermoma_bt.cli import main

    log = work / "demo.ticklog.jsonl"
    assert main(["run", str(tree), "--log", str(log), "--viz", "none"]) == 0
    yield {
        "{tree}": str(tree),
        "{yaml_tree}": str(yaml_tree),
        "{bad_tree}": str(bad_tree),
        "{world}": str(world),
        "{bad_world}": str(bad_world),
        "{dir}": str(work / "dir"),
        "{file}": str(work / "file"),
        "{log}": str(log),
        "{garbage}": str(work / "garbage.jsonl"),
    }
    after = _repo_files()
    changed = sorted(
        str(p.relative_to(fuzzing.REPO)) for p in set(before) | set(after) if before.get(p) != after.get(p)
    )
    assert not changed, f"the fuzzed command lines changed files of the repository: {changed}"


@_settings(300)
@given(case=argv_vectors())
def test_random_command_lines_are_done_or_refused_in_one_line(files, work, capsys, case):
    from capermoma_bt.cli import INTERNAL_ERROR, main

    command, argv = case
    for placeholder, path in files.items():
        argv = [a.replace(placeholder, path) for a in argv]
    with pytest.MonkeyPatch.context() as mp:
        mp.chdir(work / "dir")
        mp.delenv("CAPERMOMA_PLUGINS", raising=False)
        for target in STUBS:
            module, name = target.rsplit(".", 1)
            mp.setattr(f"{module}.{name}", _stub(name))
        t0 = time.perf_counter()
        try:
            code = main(argv)
        except SystemExit as exc:
            code = exc.code if isinstance(exc.code, int) else 2
        except _Reached:
            code = "reached"
        finally:
            seconds = time.perf_counter() - t0
            os.environ.pop("CAPERMOMA_PLUGINS", None)
    out, err = capsys.readouterr()
    what = f"capermoma {' '.join(repr(a) for a in argv)} -> {code}: {err.strip()[-500:]!r}"
    assert seconds < fuzzing.TIME_LIMIT_S, f"{what}: took {seconds:.1f} s"
    assert "Traceback" not in err + out, what
    assert code != INTERNAL_ERROR, what
    assert code in ("reached", 0, 1, 2), what
    lines = err.strip().splitlines()
    if code == 2 and lines and command not in CHECKERS:
        assert all(line.startswith("capermoma") for line in lines), what
        if not any(line.startswith("capermoma: error: ") and ":" in line[18:] for line in lines):
            assert len(lines) == 1, what
    elif code == 2 and not lines:
        assert command in CHECKERS or out.lstrip().startswith("usage:"), what


# ---------------------------------------------------------------------------------- result folders

_ODD_JSON = [None, True, -1, 0, 1e308, 10**400, -1e-300, "x", "", "nan", [], {}, [1, 2], {"a": 1}, "9" * 50]


def _json_paths(value, path=()):
    yield path
    if isinstance(value, dict):
        for k, v in value.items():
            yield from _json_paths(v, path + (k,))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            yield from _json_paths(v, path + (i,))


def _mutate_result(rnd: random.Random, text: str) -> tuple[str, str]:
    import json

    if rnd.random() < 0.2:  # bytes, not structure
        i = rnd.randrange(len(text) + 1)
        return (
            (text[:i], f"truncate at {i}")
            if rnd.random() < 0.5
            else (text[:i] + rnd.choice(["\x00", "NaN", "}", "[" * 5000, "\ufeff"]) + text[i:], f"insert at {i}")
        )
    data = json.loads(text)
    path = rnd.choice([p for p in _json_paths(data) if p])
    parent = data
    for key in path[:-1]:
        parent = parent[key]
    if rnd.random() < 0.3 and isinstance(parent, dict):
        del parent[path[-1]]
        return json.dumps(data), f"delete {path}"
    parent[path[-1]] = rnd.choice(_ODD_JSON)
    return json.dumps(data), f"set {path} = {parent[path[-1]]!r:.40}"


@pytest.fixture(scope="module")
def results_root(work) -> Path:
    from capermoma_bt.experiments.results import StageTime, TrialResult, TrialSpec, save_result

    root = work / "results"
    for i, (campaign, world, pose, obj) in enumerate(
        [
            ("exp1", "scenario1", 0, "apple"),
            ("exp1", "scenario2", 1, "apple"),
            ("exp3", "scenario2", 2, "mustard_bottle"),
        ]
    ):
        spec = TrialSpec(
            campaign=campaign,
            trial_id=f"t{i}",
            tree="trees/capermoma.xml",
            world=world,
            pose=pose,
            object_label=obj,
            seed=i,
        )
        result = TrialResult(
            spec=spec,
            outcome=("success", "failure", "error")[i],
            failure_reason="" if i == 0 else "grasp: it slipped",
            stages={"exploration": StageTime(12.0, 1.0), "grasp": StageTime(30.0, 2.5)},
            wall_s=40.0,
            metrics={"placed": True, "lifted": i == 0},
        )
        save_result(result, root / campaign / "trials" / f"t{i}.json")
    return root


@_settings(100)
@given(rnd=st.randoms(use_true_random=False), which=st.integers(0, 2))
def test_result_folders_with_damaged_trials_report_or_fail_in_one_line(results_root, work, rnd, which):
    import shutil

    from capermoma_bt.experiments import plots, report

    root = work / "mutated_results"
    shutil.rmtree(root, ignore_errors=True)
    shutil.copytree(results_root, root)
    target = sorted(root.glob("*/trials/*.json"))[which]
    text, edit = _mutate_result(rnd, target.read_text())
    target.write_text(text, encoding="utf-8", errors="surrogatepass")
    with pytest.MonkeyPatch.context() as mp:
        for name in ("stage_bars", "success_bars", "gaze_ablation"):  # the figures are not what is fuzzed here
            mp.setattr(plots, name, lambda *args, **kwargs: None)
        t0 = time.perf_counter()
        try:
            report.write_report(root, work / "REPORT.md")
        except Exception as err:  # noqa: BLE001 - the property is about every exception
            problem = fuzzing.clean_error(err, (str(target), str(root)))
            assert problem is None, f"{target.name} with {edit}: {problem}"
        seconds = time.perf_counter() - t0
    assert seconds < fuzzing.TIME_LIMIT_S, f"{target.name} with {edit}: took {seconds:.1f} s"
