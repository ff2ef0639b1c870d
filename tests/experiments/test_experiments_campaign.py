"""Campaign definitions and the runner: parallel, atomic, resumable, crash-proof, deterministic."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from capermoma_bt.cli import main
from capermoma_bt.errors import UserError
from capermoma_bt.experiments import campaign as cmp
from capermoma_bt.experiments.results import TrialSpec, load_result

HERE = Path(__file__).resolve().parent


def fake_tree(name: str) -> str:
    return f"/fake/trees/{name}"


def test_exp1_is_four_scenarios_by_five_poses_of_the_apple_with_stable_seeds():
    specs = cmp.build_campaign("exp1", resolve_tree=fake_tree)
    assert len(specs) == 20
    assert [(s.world, s.pose) for s in specs[:6]] == [("scenario1", p) for p in range(5)] + [("scenario2", 0)]
    assert {s.tree for s in specs} == {"/fake/trees/capermoma.xml"}
    assert {s.object_label for s in specs} == {"apple"} and {s.variant for s in specs} == {"full"}
    assert specs[0].trial_id == "scenario1-pose0-apple-full-r0"
    assert len({s.seed for s in specs}) == 20
    assert [s.seed for s in specs] == [s.seed for s in cmp.build_campaign("exp1", resolve_tree=fake_tree)]
    assert [s.seed for s in specs] != [s.seed for s in cmp.build_campaign("exp1", seed=1, resolve_tree=fake_tree)]
    assert len(cmp.build_campaign("exp1", trials=2, resolve_tree=fake_tree)) == 40


def test_exp2_ablations_share_exp1s_seeds_and_add_the_reference_only_when_asked():
    exp1_s2 = {s.pose: s.seed for s in cmp.build_campaign("exp1", resolve_tree=fake_tree) if s.world == "scenario2"}
    specs = cmp.build_campaign("exp2", resolve_tree=fake_tree)
    assert len(specs) == 15
    assert {(s.variant, Path(s.tree).name) for s in specs} == {
        ("no_gaze", "capermoma_no_gaze.xml"),
        ("no_reachability", "capermoma_no_reachability.xml"),
        ("full", "capermoma.xml"),
    }
    assert all(s.world == "scenario2" and s.seed == exp1_s2[s.pose] for s in specs)
    assert {s.variant for s in cmp.build_campaign("exp2", include_reference=False, resolve_tree=fake_tree)} == {
        "no_gaze",
        "no_reachability",
    }


def test_exp3_is_scenario2_pose_index_2_with_two_objects():
    specs = cmp.build_campaign("exp3", resolve_tree=fake_tree)
    assert [(s.world, s.pose, s.object_label) for s in specs] == [
        ("scenario2", 2, "mustard_bottle"),
        ("scenario2", 2, "coffee_cup"),
    ]


def test_random_layouts_are_seeded_and_a_longer_campaign_extends_a_shorter_one():
    five = cmp.build_campaign("random", trials=5, seed=3, resolve_tree=fake_tree)
    eight = cmp.build_campaign("random", trials=8, seed=3, resolve_tree=fake_tree)
    assert eight[:5] == five and len(eight) == 8
    assert all(s.options["randomize_layout"] for s in eight)
    assert len(cmp.build_campaign("random", resolve_tree=fake_tree)) == cmp.DEFAULT_RANDOM_TRIALS
    assert cmp.build_campaign("random", trials=5, seed=4, resolve_tree=fake_tree) != five
    with pytest.raises(UserError, match="unknown campaign 'exp9'"):
        cmp.build_campaign("exp9")
    with pytest.raises(UserError, match="--trials must be at least 1"):
        cmp.build_campaign("exp1", trials=0)


def spec(i: int, **options) -> TrialSpec:
    return TrialSpec(
        campaign="t",
        trial_id=f"t{i}",
        tree="trees/capermoma.xml",
        world=f"scenario{1 + i % 4}",
        pose=i % 5,
        object_label="apple",
        seed=10 + i,
        options=options,
    )


def test_campaign_runs_trials_in_processes_and_writes_each_result_and_a_csv(tmp_path, fake_trial_fn):
    specs = [spec(i) for i in range(4)] + [spec(4, behaviour="fail")]
    summary = cmp.run_campaign(specs, fake_trial_fn, tmp_path / "t", workers=2, progress=False)
    assert (summary.ran, summary.skipped, summary.successes, summary.failures, summary.errors) == (5, 0, 4, 1, 0)
    assert [r.spec for r in summary.results] == specs
    assert sorted(p.name for p in (tmp_path / "t" / "trials").iterdir()) == [f"t{i}.json" for i in range(5)]
    assert (tmp_path / "t" / "artefacts" / "t0" / "tick_log.jsonl").is_file()
    pids = {r.metrics["nonce"].split("-")[1] for r in summary.results}
    assert len(pids) == 5 and str(os.getpid()) not in pids  # a fresh process per trial
    assert all(r.wall_s > 0 for r in summary.results)
    rows = summary.csv_path.read_text().splitlines()
    assert len(rows) == 6 and rows[5].startswith("5,")
    manifest = json.loads((tmp_path / "t" / "campaign.json").read_text())
    assert [s["trial_id"] for s in manifest["specs"]] == [f"t{i}" for i in range(5)]


def test_same_seeds_give_the_same_results(tmp_path, fake_trial_fn):
    specs = [spec(i) for i in range(3)]
    a = cmp.run_campaign(specs, fake_trial_fn, tmp_path / "a", workers=2, progress=False)
    b = cmp.run_campaign(specs, fake_trial_fn, tmp_path / "b", workers=1, progress=False)
    assert [r.stages for r in a.results] == [r.stages for r in b.results]
    assert [r.outcome for r in a.results] == [r.outcome for r in b.results]


def test_crashes_dead_workers_and_timeouts_are_recorded_and_the_campaign_goes_on(tmp_path, fake_trial_fn):
    markers = tmp_path / "markers"
    markers.mkdir()
    specs = [
        spec(0, behaviour="raise", marker_dir=str(markers)),
        spec(1, behaviour="die", marker_dir=str(markers)),
        spec(2, behaviour="exit"),
        spec(3, behaviour="hang"),
        spec(4),
    ]
    summary = cmp.run_campaign(specs, fake_trial_fn, tmp_path / "c", workers=2, progress=False, wall_budget_s=8.0)
    reasons = {r.spec.trial_id: (r.outcome, r.failure_reason) for r in summary.results}
    assert reasons == {
        "t0": ("error", "crash: ValueError: bad grasp pose in t0"),
        "t1": ("error", "crash: worker process died (SIGKILL) (attempt 3 of 3)"),
        "t2": ("error", "crash: worker process exited with code 3 without a result (attempt 3 of 3)"),
        "t3": ("error", "timeout: wall-clock budget of 8 s exceeded"),
        "t4": ("success", ""),
    }
    assert "ValueError" in summary.results[0].traceback
    assert load_result(tmp_path / "c" / "trials" / "t1.json").failure_reason.startswith(
        "crash: worker process died (SIGKILL)"
    )
    assert summary.results[3].wall_s >= 8.0
    # a worker that dies is started again in a fresh process; a trial that raises is not
    assert _count(markers, "start") == {"t0": 1, "t1": cmp.MAX_ATTEMPTS}


def test_resume_runs_error_trials_again_unless_told_to_keep_them(tmp_path, fake_trial_fn):
    out, fix = tmp_path / "e", tmp_path / "fix"
    specs = [spec(0), spec(1, fixed_by=str(fix))]  # t1 raises until the file `fix` exists
    first = cmp.run_campaign(specs, fake_trial_fn, out, progress=False)
    assert [r.outcome for r in first.results] == ["success", "error"]
    assert (first.ran, first.skipped) == (2, 0)
    fix.touch()
    kept = cmp.run_campaign(specs, fake_trial_fn, out, resume=True, retry_errors=False, progress=False)
    assert (kept.ran, kept.skipped, kept.errors) == (0, 2, 1)
    again = cmp.run_campaign(specs, fake_trial_fn, out, resume=True, progress=False)  # --retry-errors: the default
    assert (again.ran, again.skipped, again.successes, again.errors) == (1, 1, 2, 0)
    assert load_result(out / "trials" / "t1.json").outcome == "success"
    assert ",error," not in again.csv_path.read_text()
    # the CLI: --resume retries errors, --no-retry-errors keeps them
    assert (
        main(
            [
                "bench",
                "exp3",
                "--trial-fn",
                fake_trial_fn,
                "--out",
                str(tmp_path / "cli"),
                "--no-progress",
                "--no-report",
            ]
        )
        == 0
    )
    assert (
        main(
            [
                "bench",
                "exp3",
                "--trial-fn",
                fake_trial_fn,
                "--out",
                str(tmp_path / "cli"),
                "--no-progress",
                "--no-report",
                "--resume",
                "--no-retry-errors",
            ]
        )
        == 0
    )


def test_bad_specs_are_refused_before_any_trial_starts(tmp_path, fake_trial_fn):
    markers = tmp_path / "markers"
    markers.mkdir()
    specs = [
        spec(0, marker_dir=str(markers)),
        TrialSpec(campaign="t", trial_id="bad", tree="x.xml", world="kitchen", pose=0, seed=0),
        TrialSpec(campaign="t", trial_id="bad2", tree="x.xml", world="scenario1", pose=7, seed=0),
    ]
    with pytest.raises(UserError, match=r"^trial bad: unknown world 'kitchen' \(and 1 more\)$"):
        cmp.run_campaign(specs, fake_trial_fn, tmp_path / "v", progress=False)
    assert list(markers.iterdir()) == [] and not (tmp_path / "v").exists()
    with pytest.raises(UserError, match="appears twice"):
        cmp.run_campaign([spec(0), spec(0)], fake_trial_fn, tmp_path / "v", progress=False)
    with pytest.raises(UserError, match="cannot import the trial function's module 'no_such_module'"):
        cmp.run_campaign([spec(0)], "no_such_module:run", tmp_path / "v", progress=False)
    with pytest.raises(UserError, match="must be written 'package.module:function'"):
        cmp.run_campaign([spec(0)], "capermoma_fake_trial", tmp_path / "v", progress=False)


def test_default_validation_names_the_missing_tree_world_pose_and_object(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "trees").mkdir()
    (tmp_path / "trees" / "capermoma.xml").write_text("<root/>")
    (tmp_path / "sim_worlds").mkdir()
    (tmp_path / "sim_worlds" / "scenario1.yaml").write_text("{}")
    tree = cmp.default_resolve_tree("capermoma.xml")
    assert Path(tree).resolve() == (tmp_path / "trees" / "capermoma.xml").resolve()
    ok = TrialSpec(campaign="t", trial_id="a", tree=tree, world="scenario1", pose=4, object_label="apple")
    cmp.default_validate_spec(ok)
    cases = [
        ({"tree": cmp.default_resolve_tree("nope.xml")}, "trial a: tree file trees/nope.xml not found"),
        ({"world": "scenario9"}, "trial a: unknown world 'scenario9'"),
        ({"pose": 5}, "trial a: pose 5 out of range; poses count from 0 to 4"),
        ({"object_label": "banana"}, "trial a: unknown object 'banana'"),
    ]
    for change, message in cases:
        bad = TrialSpec(**{**ok.to_dict(), **change})
        with pytest.raises(UserError) as err:
            cmp.default_validate_spec(bad)
        assert str(err.value).startswith(message)


def test_results_are_not_overwritten_and_resume_checks_the_specs(tmp_path, fake_trial_fn):
    out = tmp_path / "r"
    cmp.run_campaign([spec(0)], fake_trial_fn, out, progress=False)
    with pytest.raises(UserError, match="already holds trial results; pass --resume"):
        cmp.run_campaign([spec(0)], fake_trial_fn, out, progress=False)
    changed = TrialSpec(**{**spec(0).to_dict(), "seed": 99})
    with pytest.raises(UserError, match="made with other settings"):
        cmp.run_campaign([changed], fake_trial_fn, out, resume=True, progress=False)
    summary = cmp.run_campaign([spec(0), spec(1)], fake_trial_fn, out, resume=True, progress=False)
    assert (summary.ran, summary.skipped) == (1, 1)


def test_ray_backend_without_ray_says_how_to_install_it(tmp_path, fake_trial_fn, monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray -> ImportError, even where it is installed
    with pytest.raises(UserError, match=r"pip install 'capermoma-bt\[ray\]'"):
        cmp.run_campaign([spec(0)], fake_trial_fn, tmp_path / "ray", backend="ray", progress=False)
    assert (
        main(
            ["bench", "exp3", "--backend", "ray", "--trial-fn", fake_trial_fn, "--out", str(tmp_path), "--no-progress"]
        )
        == 2
    )


def _kill_first_worker(markers: Path, trial: str, stop: list) -> None:
    """Kill the worker process that runs ``trial`` as soon as its start marker appears (once)."""
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not stop:
        for path in markers.glob(f"start-{trial}-*"):
            pid = int(path.name.split("-")[2])
            os.kill(pid, signal.SIGKILL)
            return
        time.sleep(0.05)


def test_ray_backend_retries_a_killed_worker_and_gives_the_local_results(tmp_path, fake_trial_fn):
    """A small campaign on a local Ray (2 CPUs): a worker killed mid-trial is retried, not lost, and
    every result equals the local backend's for the same seed."""
    ray = pytest.importorskip("ray")
    import threading

    markers = tmp_path / "markers"
    markers.mkdir()
    specs = [spec(i, marker_dir=str(markers), sleep_s=1.5 if i == 1 else 0.0) for i in range(4)] + [
        spec(4, behaviour="raise")
    ]
    stop: list = []
    killer = threading.Thread(target=_kill_first_worker, args=(markers, "t1", stop), daemon=True)
    killer.start()
    try:
        ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
        summary = cmp.run_campaign(specs, fake_trial_fn, tmp_path / "ray", workers=2, backend="ray", progress=False)
    finally:
        stop.append(True)
        ray.shutdown()
    killer.join()
    starts = _count(markers, "start")
    assert starts["t1"] == 2 and _count(markers, "done")["t1"] == 1  # killed mid-trial, then run again
    assert summary.ran == 5 and [r.outcome for r in summary.results] == ["success"] * 4 + ["error"]
    local = cmp.run_campaign(specs, fake_trial_fn, tmp_path / "local", workers=2, progress=False)
    assert [r.stages for r in summary.results] == [r.stages for r in local.results]
    assert [(r.outcome, r.failure_reason) for r in summary.results] == [
        (r.outcome, r.failure_reason) for r in local.results
    ]
    assert summary.results[4].failure_reason == "crash: ValueError: bad grasp pose in t4"
    # every result is on disk, written by the driver
    assert {p.stem for p in (tmp_path / "ray" / "trials").glob("t*.json")} == {f"t{i}" for i in range(5)}


def test_bench_and_report_commands(tmp_path, fake_trial_fn, capsys):
    args = ["bench", "exp3", "--trial-fn", fake_trial_fn, "--out", str(tmp_path), "--no-progress", "--seed", "5"]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "2 trials (2 run, 0 resumed): 2 succeeded, 0 failed, 0 errors" in out
    assert (tmp_path / "exp3" / "REPORT.md").is_file()
    assert main(args) == 2  # results exist, no --resume
    assert "pass --resume" in capsys.readouterr().err
    assert main([*args, "--resume"]) == 0
    assert "2 trials (0 run, 2 resumed)" in capsys.readouterr().out
    assert main(["report", str(tmp_path / "exp3"), "--out", str(tmp_path / "R.md")]) == 0
    assert "coffee cup" in (tmp_path / "R.md").read_text()
    assert main(["report", str(tmp_path / "nothing")]) == 2


def _count(markers: Path, prefix: str) -> dict[str, int]:
    counts: dict[str, int] = {}
    for path in markers.iterdir():
        if path.name.startswith(prefix + "-"):
            trial = path.name.split("-")[1]
            counts[trial] = counts.get(trial, 0) + 1
    return counts


def test_a_campaign_killed_with_sigkill_and_resumed_loses_no_trial_and_repeats_none(tmp_path):
    n, sleep_s = 8, 1.5
    out, markers = tmp_path / "out", tmp_path / "markers"
    markers.mkdir()
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(HERE), os.environ.get("PYTHONPATH", "")])}
    command = [sys.executable, str(HERE / "campaign_driver.py"), str(out), str(markers), str(n), str(sleep_s)]
    proc = subprocess.Popen([*command, "0"], env=env)
    trials = out / "trials"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and len(list(trials.glob("t*.json")) if trials.is_dir() else []) < 3:
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    finished_before = {p.stem for p in trials.glob("t*.json")}
    assert 3 <= len(finished_before) < n, "the kill must land mid-way"
    started_before = _count(markers, "start")
    assert set(started_before) > finished_before  # some trials were running when the campaign died
    # The workers die with their campaign: nothing more gets written after the kill.
    time.sleep(sleep_s + 1.0)
    assert {p.stem for p in trials.glob("t*.json")} == finished_before
    assert _count(markers, "done") == {t: 1 for t in finished_before}

    resumed = subprocess.run([*command, "1"], env=env, capture_output=True, text=True, timeout=120)
    assert resumed.returncode == 0, resumed.stderr
    assert resumed.stdout.strip() == f"ran={n - len(finished_before)} skipped={len(finished_before)}"
    ids = {f"t{i:02d}" for i in range(n)}
    assert {p.stem for p in trials.glob("t*.json")} == ids
    assert not list(trials.glob(".*"))  # no temporary files left
    started, done = _count(markers, "start"), _count(markers, "done")
    assert done == {t: 1 for t in ids}  # every trial finished exactly once
    assert all(started[t] == 1 for t in finished_before)  # none of the finished ones ran again
    for t in ids:  # each result is the one finished invocation's
        nonce = load_result(trials / f"{t}.json").metrics["nonce"]
        assert (markers / f"done-{nonce}").exists()


def test_campaigns_are_a_registry_with_help_texts():
    from capermoma_bt.experiments import campaigns

    assert campaigns.campaign_names() == (
        "exp1",
        "exp2",
        "exp3",
        "random",
        "perceive",
        "perceive_gaze",
        "utility",
        "generated",
        "faults",
    )
    assert cmp.CAMPAIGNS == campaigns.campaign_names()
    help_text = campaigns.campaign_help()
    for name, campaign in campaigns.REGISTRY.items():
        assert f"{name}: {campaign.help}" in help_text
    with pytest.raises(ValueError, match="registered twice"):
        campaigns.register_campaign("exp1", "again")(lambda ctx: [])
    with pytest.raises(UserError, match="unknown campaign 'nope'"):
        cmp.build_campaign("nope", resolve_tree=lambda name: name)
