"""One trial: a tree, run on the simulated HSR in one world, measured and written down.

:func:`run_trial` opens a PyBullet session (:func:`capermoma_bt.sim.session.open_session`), hands
the skills a :class:`~capermoma_bt.framework.context.SkillContext` over it, runs the tree with the
framework's runner, and turns what happened into a :class:`~capermoma_bt.experiments.results.TrialResult`:

* the outcome, judged against the simulator's ground truth, never the tree's word alone: a grasping
  tree succeeds when the target was really lifted at least 5 cm and held between the fingers (the
  thesis' criterion); whether it then came to rest in the place region is recorded beside it
  (``placed``), since the thesis did not place; a perceiving tree succeeds only when the map it made
  is of the target (not of a decoy);
* the time of each stage, attributed by which skill was running (each skill class declares its
  ``stage``), as sim seconds plus compute seconds;
* the files: the result JSON, the tick log, a top-down PNG of the map and the robot's path, and one
  CSV row in the thesis' columns.

:func:`run_trial_spec` is the trial function of campaigns (``capermoma bench``); :func:`validate_spec`
checks a spec against the real world files before any trial starts.
"""

from __future__ import annotations

import functools
import os
import time
import traceback
import warnings
from collections.abc import Iterable, Mapping
from pathlib import Path

import numpy as np

from capermoma_bt.errors import UserError, WallClockGuard
from capermoma_bt.experiments.honesty import GroundTruthFence
from capermoma_bt.experiments.judge import judge, stage_of_skills, stage_times
from capermoma_bt.experiments.observer import TrialObserver
from capermoma_bt.experiments.oracle import oracle_bound_for
from capermoma_bt.experiments.plots import draw_trial_map
from capermoma_bt.experiments.results import TrialResult, TrialSpec, save_result
from capermoma_bt.experiments.results_csv import append_csv_row
from capermoma_bt.experiments.settings import (
    DEFAULT_CAMERA_SIZE,
    DEFAULT_DETECTOR,
    DEFAULT_MAX_SIM_TIME,
    DEFAULT_TICK_RATE_HZ,
    TREES_DIR,
    TRIAL_OPTIONS,
    TrialSettings,
    resolve_tree,
    run_command,
)
from capermoma_bt.faults.inject import install_faults
from capermoma_bt.framework.builder import build_tree
from capermoma_bt.framework.context import SkillContext
from capermoma_bt.framework.registry import DETECTORS_GROUP, load_group, load_plugins
from capermoma_bt.framework.runner import run_built
from capermoma_bt.framework.treefile import load_tree
from capermoma_bt.framework.validate import validate
from capermoma_bt.framework.viz import make_view
from capermoma_bt.perception.detection import Detector
from capermoma_bt.robot.sensing import parse_sensing
from capermoma_bt.sim import world_file as worldmod
from capermoma_bt.sim.session import open_session

#: Names other modules and the tests read from here (they live in the modules named above).
__all__ = [
    "DEFAULT_CAMERA_SIZE",
    "DEFAULT_DETECTOR",
    "DEFAULT_MAX_SIM_TIME",
    "DEFAULT_TICK_RATE_HZ",
    "TREES_DIR",
    "TRIAL_OPTIONS",
    "TrialSettings",
    "describe_detector",
    "open_trial",
    "resolve_tree",
    "run_command",
    "run_spec",
    "run_trial",
    "run_trial_spec",
    "stage_of_skills",
    "validate_spec",
]


def validate_spec(spec: TrialSpec) -> None:
    """Check a trial before it runs: the tree, the world, the pose, the object, the options, the plugins.

    The campaign calls this for every spec before its first trial, so that a bad configuration (an
    unknown detector, a bad ``CAPERMOMA_PLUGINS``, a missing tree or world, a bad option, a tree
    that needs a skill no loaded plugin provides) is one line and exit 2, not a campaign of errors.
    """
    where = f"trial {spec.trial_id}"
    try:
        tree = resolve_tree(spec.tree)
        world = worldmod.load_world(spec.world)
    except UserError as err:
        raise UserError(str(err), where=where) from None
    n = len(world.target.poses)
    if not 0 <= spec.pose < n:
        raise UserError(f"pose {spec.pose} out of range for {spec.world}: it has poses 0..{n - 1}", where=where)
    if spec.object_label is not None and spec.object_label not in world.catalog:
        raise UserError(f"unknown object {spec.object_label!r}; known: {', '.join(sorted(world.catalog))}", where=where)
    settings = TrialSettings.from_options(spec.options, where=where)
    _check_plugins(str(tree), settings.detector, os.environ.get("CAPERMOMA_PLUGINS"), where)


def _check_plugins(tree: str, detector: str, plugins_env: str | None, where: str) -> None:
    """The plugins load, the detector is installed, and the tree validates against the loaded skills."""
    problem = _plugin_problem(tree, detector, plugins_env)
    if problem:
        raise UserError(problem, where=where)


@functools.lru_cache(maxsize=64)
def _plugin_problem(tree: str, detector: str, plugins_env: str | None) -> str | None:
    """What is wrong with the plugins for this tree and detector, or None.

    A memo of a pure check (``plugins_env``, the value of ``CAPERMOMA_PLUGINS``, is part of the key):
    a campaign checks the same few combinations for every one of its specs.
    """
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            plugins = load_plugins()
            detectors = load_group(DETECTORS_GROUP, Detector)
        if detector not in detectors:
            return (
                f"detector {detector!r} is not installed; installed: {', '.join(detectors) or 'none'} "
                "(see capermoma plugins list)"
            )
        diagnostics = validate(load_tree(tree, strict=False), plugins.catalog())
    except UserError as err:
        return str(err)
    if diagnostics:
        more = f" (and {len(diagnostics) - 1} more)" if len(diagnostics) > 1 else ""
        return f"{diagnostics[0]}{more}"
    return None


def open_trial(
    world: str | Path,
    *,
    pose: int = 0,
    seed: int = 0,
    object_label: str | None = None,
    gui: bool = False,
    detector: str = "oracle",
    detector_params: dict | None = None,
    camera_size: tuple[int, int] = (320, 240),
    depth_noise: bool = True,
    sensing: str = "",
):
    """The simulation session and the skills' context for one trial."""
    session = open_session(
        world,
        pose=pose,
        seed=seed,
        gui=gui,
        object_label=object_label,
        camera_size=camera_size,
        depth_noise=depth_noise,
        sensing=parse_sensing(sensing),
    )
    params = {
        "seed": seed,
        "world": str(world),
        "pose": pose,
        "target_label": session.world.target_label,
        "place_target": session.world.place_target,
        "detector": detector,
        "detector_params": dict(detector_params or {}),
        "sensing": parse_sensing(sensing).canonical(),
    }
    context = SkillContext(
        robot=session.robot,
        clock=session,
        world=session.world,
        rng=np.random.default_rng(np.random.SeedSequence([seed, 7717])),
        params=params,
    )
    return context, session


def run_trial(
    tree: str | Path,
    world: str | Path,
    *,
    pose: int = 0,
    seed: int = 0,
    object_label: str | None = None,
    variant: str = "full",
    campaign: str = "run",
    trial_id: str | None = None,
    out_dir: str | Path | None = None,
    viz: str = "none",
    watch: Iterable[str] = (),
    gui: bool = False,
    detector: str = DEFAULT_DETECTOR,
    detector_params: dict | None = None,
    max_sim_time: float = DEFAULT_MAX_SIM_TIME,
    tick_rate_hz: float = DEFAULT_TICK_RATE_HZ,
    camera_size: tuple[int, int] = DEFAULT_CAMERA_SIZE,
    speed: float = 0.0,
    write_csv: bool = True,
    oracle_bound: bool = True,
    console=None,
    main_tree: str | None = None,
    external: Mapping[str, str] | None = None,
    faults: str = "",
    sensing: str = "",
    fence_ground_truth: bool = False,
) -> TrialResult:
    """Run ``tree`` in ``world`` once and return (and, with ``out_dir``, write) its result.

    ``main_tree`` picks the tree to execute (``--main-tree``); ``external`` sets root blackboard
    entries before the first tick (``--set KEY=VALUE``); ``faults`` is a ``--faults`` spec
    (docs/faults.md); ``sensing`` a ``--sensing`` spec (docs/robot.md). The keyword arguments become a :class:`TrialSpec` whose options hold the settings, and
    :func:`run_spec` runs it: the very path a campaign's trial takes.
    """
    tree_path = resolve_tree(tree)
    settings = TrialSettings(
        detector=detector,
        detector_params=dict(detector_params or {}),
        max_sim_time=float(max_sim_time),
        tick_rate_hz=float(tick_rate_hz),
        camera_size=(int(camera_size[0]), int(camera_size[1])),
        main_tree=main_tree,
        external=dict(external or {}),
        faults=TrialSettings.from_options({"faults": faults}).faults,
        sensing=TrialSettings.from_options({"sensing": sensing}).sensing,
    )
    trial_id = trial_id or f"{Path(str(world)).stem}-pose{pose}-{object_label or 'target'}-{variant}-s{seed}"
    spec = TrialSpec(
        campaign=campaign,
        trial_id=trial_id,
        tree=str(tree_path),
        world=str(world),
        pose=pose,
        object_label=object_label,
        seed=seed,
        variant=variant,
        options=settings.to_options(),
    )
    return run_spec(
        spec,
        out_dir,
        viz=viz,
        watch=watch,
        gui=gui,
        speed=speed,
        write_csv=write_csv,
        oracle_bound=oracle_bound,
        console=console,
        fence_ground_truth=fence_ground_truth,
    )


def run_spec(
    spec: TrialSpec,
    out_dir: str | Path | None = None,
    *,
    viz: str = "none",
    watch: Iterable[str] = (),
    gui: bool = False,
    speed: float = 0.0,
    write_csv: bool = True,
    oracle_bound: bool = True,
    console=None,
    fence_ground_truth: bool = False,
) -> TrialResult:
    """Run one trial from its spec alone: world, pose, object, seed and ``spec.options`` fix it.

    ``capermoma run --world`` and the campaigns' :func:`run_trial_spec` both come here; what only
    one of them passes (``viz``, ``watch``, ``speed``, ``console``, ``write_csv``) is presentation
    and never reaches the simulation or the skills. (``gui`` opens PyBullet's window; the camera
    renders with the same software renderer either way.) ``fence_ground_truth`` hands the skills the
    honesty guard's stand-ins (:mod:`capermoma_bt.experiments.honesty`); the metrics then list every
    read of ground truth (``ground_truth_reads``).
    """
    wall0 = time.perf_counter()
    settings = TrialSettings.from_options(spec.options, where=f"trial {spec.trial_id}")
    tree_path = resolve_tree(spec.tree)
    doc = load_tree(tree_path, main_tree=settings.main_tree)
    plugins = load_plugins()
    trial_id, world, seed = spec.trial_id, spec.world, spec.seed
    out = Path(out_dir) if out_dir is not None else None
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
    context, session = open_trial(
        world,
        pose=spec.pose,
        seed=seed,
        object_label=spec.object_label,
        gui=gui,
        detector=settings.detector,
        detector_params=dict(settings.detector_params),
        camera_size=settings.camera_size,
        sensing=settings.sensing,
    )
    observer = TrialObserver(session)
    try:
        observer.faults = install_faults(settings.faults, session=session, context=context, seed=seed)
        fence = GroundTruthFence(allow_segmentation=settings.detector == "oracle") if fence_ground_truth else None
        if fence is not None:
            fence.install(context)
        detector_info = describe_detector(settings.detector, session.world.target_label, dict(settings.detector_params))
        try:
            oracle = oracle_bound_for(session) if oracle_bound else {}
        except (Exception, WallClockGuard) as exc:  # noqa: BLE001 - the bound is a comparison, never a reason to lose a trial
            oracle = {"oracle_error": f"{type(exc).__name__}: {exc}"}
        built = build_tree(
            doc, plugins.catalog(), plugins.skill_classes(), context, external=dict(settings.external) or None
        )
        if observer.faults is not None:
            observer.faults.install_tree(built)
        session.robot.camera_frame()  # the first frame and scan arrive before the first tick
        session.robot.laser_scan()
        log_path = out / f"{trial_id}.ticklog.jsonl" if out is not None else None
        header = {
            "seed": seed,
            "world": str(world),
            "pose": spec.pose,
            "object": spec.object_label,
            "variant": spec.variant,
            "tree": str(tree_path),
            "options": settings.to_options(),
            "run_command": run_command(spec),
        }
        view = make_view(viz, console=console, watch=watch) if console is not None else make_view(viz, watch=watch)
        result = run_built(
            built,
            observer,
            tick_rate_hz=settings.tick_rate_hz,
            max_sim_time=settings.max_sim_time,
            view=view,
            log_path=log_path,
            watch=watch,
            hooks=plugins.hooks,
            header=header,
            speed=speed,
            context=context,
        )
        outcome, reason, metrics = judge(built, result, observer, context)
        metrics.update(oracle)
        metrics.update(detector_info)
        metrics["sensing"] = settings.sensing
        metrics["trajectory_sha256"] = observer.trajectory_sha256()
        metrics.update(observer.localisation_metrics())  # only under --sensing odometry
        if fence is not None:
            metrics["ground_truth_reads"] = list(fence.reads)
        if observer.faults is not None:
            metrics.update(observer.faults.metrics())
        stages = stage_times(built, result, 1.0 / settings.tick_rate_hz)
        artefacts: dict[str, str] = {}
        if out is not None:
            artefacts["tick_log"] = str(log_path)
            png = out / f"{trial_id}.map.png"
            try:
                draw_trial_map(png, context, observer, title=f"{trial_id}: {outcome} {reason}".strip())
                artefacts["map_png"] = str(png)
            except Exception as exc:  # noqa: BLE001 - a picture must never lose a trial
                metrics["map_png_error"] = f"{type(exc).__name__}: {exc}"
        trial = TrialResult(
            spec=spec,
            outcome=outcome,
            failure_reason=reason,
            stages=stages,
            wall_s=time.perf_counter() - wall0,
            metrics=metrics,
            artefacts=artefacts,
            run_command=run_command(spec),
        )
    finally:
        observer.close()
    if out is not None:
        save_result(trial, out / f"{trial_id}.result.json")
        trial.artefacts["result_json"] = str(out / f"{trial_id}.result.json")
        if write_csv:
            append_csv_row(trial, out / "trials.csv")
    return trial


def describe_detector(name: str, label: str, params: dict | None = None) -> dict[str, str]:
    """Check that detector ``name`` is installed and knows ``label``; what results record of it.

    Raises:
        UserError: the detector is not installed, refuses a parameter or does not know the label
            (the learned detector names the labels it was trained on).
    """
    entries = load_group(DETECTORS_GROUP, Detector)
    if name not in entries:
        raise UserError(f"detector '{name}' is not installed (installed: {', '.join(sorted(entries)) or 'none'})")
    detector = entries[name].obj(labels=[label], **dict(params or {}))
    return {"detector": name, "detector_weights_sha256": "", **detector.provenance()}


def run_trial_spec(spec: TrialSpec, artefact_dir: str | Path) -> TrialResult:
    """The trial function of campaigns: run ``spec`` and put its files in ``artefact_dir``."""
    try:
        return run_spec(spec, artefact_dir, write_csv=False)
    except WallClockGuard as guard:  # not the seed's doing: an error, which --resume runs again
        return TrialResult(
            spec=spec,
            outcome="error",
            failure_reason=f"timeout: wall-clock guard: {guard.reason}",
            run_command=run_command(spec),
        )
    except Exception as exc:  # noqa: BLE001 - a crash is the trial's result, the campaign goes on
        return TrialResult(
            spec=spec,
            outcome="error",
            failure_reason=f"crash: {type(exc).__name__}: {exc}",
            traceback=traceback.format_exc(),
        )
