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
import hashlib
import json
import math
import os
import shlex
import struct
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Mapping

import numpy as np

from capermoma_bt.errors import UserError, WallClockGuard
from capermoma_bt.experiments.results import (STAGES, StageTime, TickRecord, TrialResult, TrialSpec,
                                              append_csv_row, save_result, stage_times_from_ticks)

#: The project's trees/ folder; a tree given by name (``capermoma``) is looked up there.
TREES_DIR = Path(__file__).resolve().parents[2] / "trees"


def resolve_tree(name_or_path: str | Path) -> Path:
    """A tree file from a path or a name in trees/ (``capermoma`` -> trees/capermoma.xml)."""
    path = Path(name_or_path)
    if path.is_file():
        return path
    for suffix in (".xml", ".yaml", ".yml"):
        candidate = TREES_DIR / f"{name_or_path}{suffix}"
        if candidate.is_file():
            return candidate
    names = sorted({p.stem for p in TREES_DIR.glob("*.xml")})
    raise UserError(f"tree {name_or_path!r} not found; give a path or one of: {', '.join(names)}")


# ------------------------------------------------------------------------------------------------
# the settings of a trial: ONE place for the defaults of `capermoma run --world` and `capermoma bench`
# ------------------------------------------------------------------------------------------------

#: The detector plugin a trial uses when none is named (``run --detector``, ``bench --detector``).
DEFAULT_DETECTOR = "oracle"
#: Simulated seconds a trial may use before it fails as a timeout (``run --max-sim-time``, ``bench --sim-budget``).
DEFAULT_MAX_SIM_TIME = 900.0
#: Ticks per simulated second.
DEFAULT_TICK_RATE_HZ = 10.0
#: The head camera's (width, height); the intrinsics scale with it.
DEFAULT_CAMERA_SIZE = (320, 240)
#: The keys of ``TrialSpec.options`` that the trial function reads (anything else is a bad option).
TRIAL_OPTIONS = ("detector", "detector_params", "sim_budget_s", "tick_rate_hz", "camera_size", "randomize_layout",
                 "main_tree", "external", "faults")


@dataclass(frozen=True)
class TrialSettings:
    """Everything besides the spec's world, pose, object and seed that shapes a trial's trajectory.

    ``capermoma run --world`` and ``capermoma bench`` both turn their flags into a spec's
    ``options`` and read them back with :meth:`from_options`, so the two build the same trial from
    the same seed, and :func:`run_command` writes the ``capermoma run`` line that reproduces a
    campaign's trial. The defaults live here and nowhere else.
    """

    detector: str = DEFAULT_DETECTOR
    detector_params: Mapping[str, Any] = field(default_factory=dict)
    max_sim_time: float = DEFAULT_MAX_SIM_TIME
    tick_rate_hz: float = DEFAULT_TICK_RATE_HZ
    camera_size: tuple[int, int] = DEFAULT_CAMERA_SIZE
    #: the tree to execute (``--main-tree``); ``None``: the file's main tree
    main_tree: str | None = None
    #: root blackboard entries set before the first tick (``--set KEY=VALUE``), as written
    external: Mapping[str, str] = field(default_factory=dict)
    #: the faults to inject (``--faults``), as :func:`capermoma_bt.faults.canonical` writes them; "" for none
    faults: str = ""

    @classmethod
    def from_options(cls, options: Mapping[str, Any], *, where: str | None = None) -> "TrialSettings":
        """The settings in a spec's options (missing keys take the defaults).

        Raises:
            UserError: an unknown key or a value of the wrong kind (one line, naming ``where``).
        """
        unknown = sorted(set(options) - set(TRIAL_OPTIONS))
        if unknown:
            raise UserError(f"unknown trial option(s) {', '.join(map(repr, unknown))}; known: {', '.join(TRIAL_OPTIONS)}",
                            where=where)

        def number(key: str, default: float) -> float:
            value = options.get(key, default)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
                    or value <= 0:
                raise UserError(f"option {key} must be a positive finite number, not {value!r}", where=where)
            return float(value)

        detector = options.get("detector", DEFAULT_DETECTOR)
        if not isinstance(detector, str) or not detector.strip():
            raise UserError(f"option detector must be a detector plugin's name, not {detector!r}", where=where)
        params = options.get("detector_params") or {}
        if not isinstance(params, dict):
            raise UserError(f"option detector_params must be a JSON object, not {params!r}", where=where)
        camera = options.get("camera_size", list(DEFAULT_CAMERA_SIZE))
        if not (isinstance(camera, (list, tuple)) and len(camera) == 2
                and all(isinstance(v, int) and not isinstance(v, bool) and 8 <= v <= 4096 for v in camera)):
            raise UserError(f"option camera_size must be [width, height] in pixels (8..4096), not {camera!r}",
                            where=where)
        if options.get("randomize_layout", True) is not True:
            raise UserError("option randomize_layout can only be true: a seeded trial always jitters its world "
                            "(the world file's randomize section)", where=where)
        main_tree = options.get("main_tree")
        if main_tree is not None and (not isinstance(main_tree, str) or not main_tree.strip()):
            raise UserError(f"option main_tree must be a BehaviorTree ID, not {main_tree!r}", where=where)
        external = options.get("external") or {}
        if not (isinstance(external, dict) and all(isinstance(k, str) and isinstance(v, str)
                                                   for k, v in external.items())):
            raise UserError(f"option external must map blackboard keys to strings, not {external!r}", where=where)
        from capermoma_bt.faults import canonical, parse_faults

        faults = canonical(parse_faults(options.get("faults"), where=f"{where}: option faults" if where else "option faults"))
        return cls(detector=detector, detector_params=dict(params), max_sim_time=number("sim_budget_s", DEFAULT_MAX_SIM_TIME),
                   tick_rate_hz=number("tick_rate_hz", DEFAULT_TICK_RATE_HZ), camera_size=(int(camera[0]), int(camera[1])),
                   main_tree=main_tree, external=dict(external), faults=faults)

    def to_options(self) -> dict[str, Any]:
        """The options that give these settings (only those that differ from the defaults)."""
        out: dict[str, Any] = {}
        if self.detector != DEFAULT_DETECTOR:
            out["detector"] = self.detector
        if self.detector_params:
            out["detector_params"] = dict(self.detector_params)
        if self.max_sim_time != DEFAULT_MAX_SIM_TIME:
            out["sim_budget_s"] = self.max_sim_time
        if self.tick_rate_hz != DEFAULT_TICK_RATE_HZ:
            out["tick_rate_hz"] = self.tick_rate_hz
        if tuple(self.camera_size) != DEFAULT_CAMERA_SIZE:
            out["camera_size"] = list(self.camera_size)
        if self.main_tree is not None:
            out["main_tree"] = self.main_tree
        if self.external:
            out["external"] = dict(self.external)
        if self.faults:
            out["faults"] = self.faults
        return out


def _shell_path(path: str) -> str:
    """A path as short as it can be written from the current directory."""
    try:
        return os.path.relpath(Path(path).resolve(), Path.cwd()) if Path(path).resolve().is_relative_to(Path.cwd()) \
            else str(path)
    except (OSError, ValueError):
        return str(path)


def run_command(spec: TrialSpec) -> str:
    """The ``capermoma run`` line that runs ``spec``'s trial again, tick for tick (campaigns record it).

    Every setting is written out, defaults included, so that the line keeps meaning the same trial
    when a default changes.
    """
    settings = TrialSettings.from_options(spec.options, where=f"trial {spec.trial_id}")
    words = ["capermoma", "run", _shell_path(spec.tree), "--world", _shell_path(spec.world)
             if spec.world.endswith((".yaml", ".yml")) else spec.world, "--pose", str(spec.pose)]
    if spec.object_label is not None:
        words += ["--object", spec.object_label]
    words += ["--seed", str(spec.seed), "--detector", settings.detector]
    if settings.detector_params:
        words += ["--detector-params", json.dumps(dict(settings.detector_params), sort_keys=True)]
    words += ["--max-sim-time", f"{settings.max_sim_time:g}", "--tick-rate", f"{settings.tick_rate_hz:g}",
              "--camera", f"{settings.camera_size[0]}x{settings.camera_size[1]}"]
    if settings.main_tree is not None:
        words += ["--main-tree", settings.main_tree]
    for key, value in sorted(settings.external.items()):
        words += ["--set", f"{key}={value}"]
    if settings.faults:
        words += ["--faults", settings.faults]
    return shlex.join(words)


def validate_spec(spec: TrialSpec) -> None:
    """Check a trial before it runs: the tree, the world, the pose, the object, the options, the plugins.

    The campaign calls this for every spec before its first trial, so that a bad configuration (an
    unknown detector, a bad ``CAPERMOMA_PLUGINS``, a missing tree or world, a bad option, a tree
    that needs a skill no loaded plugin provides) is one line and exit 2, not a campaign of errors.
    """
    from capermoma_bt.sim import world as worldmod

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
        raise UserError(f"unknown object {spec.object_label!r}; known: {', '.join(sorted(world.catalog))}",
                        where=where)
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
    import warnings

    from capermoma_bt.framework.registry import load_group, load_plugins
    from capermoma_bt.framework.treefile import load_tree
    from capermoma_bt.framework.validate import validate
    from capermoma_bt.perception.detection import Detector

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            plugins = load_plugins()
            detectors = load_group("capermoma_bt.detectors", Detector)
        if detector not in detectors:
            return (f"detector {detector!r} is not installed; installed: {', '.join(detectors) or 'none'} "
                    "(see capermoma plugins list)")
        diagnostics = validate(load_tree(tree, strict=False), plugins.catalog())
    except UserError as err:
        return str(err)
    if diagnostics:
        more = f" (and {len(diagnostics) - 1} more)" if len(diagnostics) > 1 else ""
        return f"{diagnostics[0]}{more}"
    return None


# ------------------------------------------------------------------------------------------------
# watching the simulation between ticks
# ------------------------------------------------------------------------------------------------

@dataclass
class _Observer:
    """The simulation the runner steps, with the ground truth sampled after every step."""

    session: Any
    #: the trial's fault injector (:mod:`capermoma_bt.faults`), told of every step; None without faults
    faults: Any = None
    lifted_ever: bool = False
    lifted_at: float | None = None
    path: list[tuple[float, float, float]] = field(default_factory=list)
    #: A running SHA-256 over the state after every step (sim time, base pose, joint positions, the
    #: target's true pose), bit for bit: two trials with the same digest moved the same, tick for tick.
    trajectory: Any = field(default_factory=hashlib.sha256)

    def now(self) -> float:
        return self.session.now()

    def step(self, dt: float) -> float:
        t = self.session.step(dt)
        # The simulator renders the head camera and casts the laser here, between ticks: on a real
        # robot the sensors deliver these, so their cost must not count as the skills' compute time.
        robot = self.session.robot
        robot.camera_frame()
        robot.laser_scan()
        if self.faults is not None:
            self.faults.after_step(t)
        gt = self.session.world.ground_truth
        if gt.lifted():
            if not self.lifted_ever:
                self.lifted_at = t
            self.lifted_ever = True
        pose = self.session.robot.base_pose()
        self.path.append((pose.x, pose.y, pose.theta))
        joints = robot.joint_positions()
        target, orientation = gt.pose(gt.target_name)
        values = [t, pose.x, pose.y, pose.theta, *(joints[name] for name in sorted(joints)),
                  *np.asarray(target, float).tolist(), *np.asarray(orientation, float).tolist()]
        self.trajectory.update(struct.pack(f"<{len(values)}d", *values))
        return t

    def trajectory_sha256(self) -> str:
        """The digest of the trajectory so far (hex)."""
        return self.trajectory.hexdigest()

    def state_digest(self) -> str:
        """The first 16 hex digits of :meth:`trajectory_sha256`: the runner writes it into each tick record."""
        return self.trajectory.hexdigest()[:16]

    def close(self) -> None:
        self.session.close()


def open_trial(world: str | Path, *, pose: int = 0, seed: int = 0, object_label: str | None = None,
               gui: bool = False, detector: str = "oracle", detector_params: dict | None = None,
               camera_size: tuple[int, int] = (320, 240), depth_noise: bool = True):
    """The simulation session and the skills' context for one trial."""
    from capermoma_bt.framework.context import SkillContext
    from capermoma_bt.sim.session import open_session

    session = open_session(world, pose=pose, seed=seed, gui=gui, object_label=object_label,
                           camera_size=camera_size, depth_noise=depth_noise)
    params = {"seed": seed, "world": str(world), "pose": pose, "target_label": session.world.target_label,
              "place_target": session.world.place_target, "detector": detector,
              "detector_params": dict(detector_params or {})}
    context = SkillContext(robot=session.robot, clock=session, world=session.world,
                           rng=np.random.default_rng(np.random.SeedSequence([seed, 7717])), params=params)
    return context, session


# ------------------------------------------------------------------------------------------------
# stage attribution and ground-truth judgement
# ------------------------------------------------------------------------------------------------

def stage_of_skills(built) -> dict[str, str]:
    """Node ID -> stage, as each skill declares it (``Skill.stage``, the catalogue's ``stage``)."""
    out: dict[str, str] = {}
    for info in built.nodes:
        spec = built.catalog.get(info.node_id) if built.catalog is not None else None
        stage = (spec.stage if spec is not None else None) or \
            getattr(getattr(info.behaviour, "skill", None), "stage", None)
        if stage in STAGES:
            out[info.node_id] = stage
    return out


def stage_times(built, result, tick_dt: float) -> dict[str, StageTime]:
    """Each stage's sim and compute time from what was running in each tick."""
    ticks = result.running_by_tick
    records: list[TickRecord] = []
    for i, (_tick, sim_time, paths) in enumerate(ticks):
        nxt = ticks[i + 1][1] if i + 1 < len(ticks) else sim_time + (tick_dt if result.outcome == "TIMEOUT" else 0.0)
        running = tuple(built.info(built.node(p)).node_id for p in paths)
        records.append(TickRecord(sim_dt=max(nxt - sim_time, 0.0), running=running))
    records.append(TickRecord(sim_dt=0.0, compute_s=dict(result.compute_time_by_skill)))
    return stage_times_from_ticks(records, stage_of_skills(built))


def _node_ids(built) -> set[str]:
    return {info.node_id for info in built.nodes}


def _target_in_region(session) -> bool:
    """Ground truth: the target rests inside the place region, on its surface, not in the hand."""
    place = session.world.place_target
    if not place:
        return False
    gt = session.world.ground_truth
    pos, _ = gt.pose(gt.target_name)
    center = np.asarray(place["center"], float)[:2]
    yaw = float(place.get("yaw", 0.0))
    c, s = math.cos(-yaw), math.sin(-yaw)
    d = pos[:2] - center
    local = np.array([c * d[0] - s * d[1], s * d[0] + c * d[1]])
    half = np.asarray(place["size"], float)[:2] / 2.0
    held = any(gt.fingers_touching(gt.target_body))
    return bool(np.all(np.abs(local) <= half + 0.02) and pos[2] >= float(place["height"]) - 0.02 and not held)


def _mapped_object(session, context) -> tuple[str | None, float | None]:
    """Which object the target map is of (the nearest object to the map's centre) and how far off."""
    model = context.services.get("world_model")
    if model is None:
        return None, None
    pts, _ = model.mapper.target_cloud()
    if len(pts) == 0:
        return None, None
    centre = pts.mean(axis=0)
    gt = session.world.ground_truth
    best, best_d = None, math.inf
    for name in session.world.built.objects:
        pos, _ = gt.start_poses[name]  # where the objects stood while they were being mapped
        d = float(np.linalg.norm(pos - centre))
        if d < best_d:
            best, best_d = name, d
    return best, best_d


def judge(built, result, observer: _Observer, context) -> tuple[str, str, dict[str, Any]]:
    """(outcome, failure reason, metrics) from the run and the ground truth."""
    session = observer.session
    gt = session.world.ground_truth
    ids = _node_ids(built)
    metrics: dict[str, Any] = {"tree_outcome": result.outcome, "ticks": result.ticks,
                               "sim_time_s": round(result.sim_time, 3)}
    grasps = "GraspObject" in ids
    places = "PlaceObject" in ids
    if grasps:
        metrics["grasped"] = observer.lifted_ever
    if observer.lifted_at is not None:
        metrics["lifted_at_s"] = round(observer.lifted_at, 3)
    if places:
        metrics["placed"] = _target_in_region(session)
    mapped, offset = _mapped_object(session, context)
    if mapped is not None:
        metrics["mapped_object"] = mapped
        metrics["mapped_offset_m"] = round(offset, 4)
    for key, fn in (("base_contacts", "base_contacts"), ("object_displacement_m", "max_displacement")):
        value = getattr(gt, fn, None)
        if callable(value):
            try:
                metrics[key] = value()
            except Exception:  # noqa: BLE001 - a metric that cannot be read is left out
                pass
    if getattr(result, "wall_guard", None):
        # a wall-clock guard ended the run: the machine's doing, not the seed's, so no outcome of the task
        return "error", result.wall_guard, metrics
    failures = result.failures
    reason = failures[-1]["reason"] if failures else ""
    if result.outcome == "TIMEOUT":
        reason = f"timeout: sim-time budget spent ({reason})" if reason else "timeout: sim-time budget spent"
    if grasps:
        # The thesis' criterion: the robot holds the object, lifted off the table. Placing is our
        # addition and is judged on its own (metrics placed / place_failure), so that the grasp
        # outcomes compare with the thesis'.
        if observer.lifted_ever:
            if places and not metrics["placed"]:
                metrics["place_failure"] = (reason or "the tree succeeded but the target does not rest in the "
                                            "place region") if result.outcome == "SUCCESS" else (reason or result.outcome.lower())
            return "success", "", metrics
        if result.outcome == "SUCCESS":
            return "failure", "false_success: the tree succeeded but the target was never lifted", metrics
        return "failure", reason or result.outcome.lower(), metrics
    if result.outcome != "SUCCESS":
        return "failure", reason or result.outcome.lower(), metrics
    if mapped is not None and mapped != gt.target_name:
        return "failure", f"wrong_object: the map is of {mapped}, not the target {gt.target_name}", metrics
    return "success", "", metrics


# ------------------------------------------------------------------------------------------------
# running one trial
# ------------------------------------------------------------------------------------------------

def run_trial(tree: str | Path, world: str | Path, *, pose: int = 0, seed: int = 0,
              object_label: str | None = None, variant: str = "full", campaign: str = "run",
              trial_id: str | None = None, out_dir: str | Path | None = None, viz: str = "none",
              watch: Iterable[str] = (), gui: bool = False, detector: str = DEFAULT_DETECTOR,
              detector_params: dict | None = None, max_sim_time: float = DEFAULT_MAX_SIM_TIME,
              tick_rate_hz: float = DEFAULT_TICK_RATE_HZ, camera_size: tuple[int, int] = DEFAULT_CAMERA_SIZE,
              speed: float = 0.0, write_csv: bool = True, oracle_bound: bool = True, console=None,
              main_tree: str | None = None, external: Mapping[str, str] | None = None,
              faults: str = "") -> TrialResult:
    """Run ``tree`` in ``world`` once and return (and, with ``out_dir``, write) its result.

    ``main_tree`` picks the tree to execute (``--main-tree``); ``external`` sets root blackboard
    entries before the first tick (``--set KEY=VALUE``); ``faults`` is a ``--faults`` spec
    (docs/faults.md). The keyword arguments become a :class:`TrialSpec` whose options hold the settings, and
    :func:`run_spec` runs it: the very path a campaign's trial takes.
    """
    tree_path = resolve_tree(tree)
    settings = TrialSettings(detector=detector, detector_params=dict(detector_params or {}),
                             max_sim_time=float(max_sim_time), tick_rate_hz=float(tick_rate_hz),
                             camera_size=(int(camera_size[0]), int(camera_size[1])),
                             main_tree=main_tree, external=dict(external or {}),
                             faults=TrialSettings.from_options({"faults": faults}).faults)
    trial_id = trial_id or f"{Path(str(world)).stem}-pose{pose}-{object_label or 'target'}-{variant}-s{seed}"
    spec = TrialSpec(campaign=campaign, trial_id=trial_id, tree=str(tree_path), world=str(world), pose=pose,
                     object_label=object_label, seed=seed, variant=variant, options=settings.to_options())
    return run_spec(spec, out_dir, viz=viz, watch=watch, gui=gui, speed=speed, write_csv=write_csv,
                    oracle_bound=oracle_bound, console=console)


def run_spec(spec: TrialSpec, out_dir: str | Path | None = None, *, viz: str = "none", watch: Iterable[str] = (),
             gui: bool = False, speed: float = 0.0, write_csv: bool = True, oracle_bound: bool = True,
             console=None) -> TrialResult:
    """Run one trial from its spec alone: world, pose, object, seed and ``spec.options`` fix it.

    ``capermoma run --world`` and the campaigns' :func:`run_trial_spec` both come here; what only
    one of them passes (``viz``, ``watch``, ``speed``, ``console``, ``write_csv``) is presentation
    and never reaches the simulation or the skills. (``gui`` opens PyBullet's window; the camera
    renders with the same software renderer either way.)
    """
    from capermoma_bt.framework.builder import build_tree
    from capermoma_bt.framework.registry import load_plugins
    from capermoma_bt.framework.runner import run_built
    from capermoma_bt.framework.treefile import load_tree
    from capermoma_bt.framework.viz import make_view

    wall0 = time.perf_counter()
    settings = TrialSettings.from_options(spec.options, where=f"trial {spec.trial_id}")
    tree_path = resolve_tree(spec.tree)
    doc = load_tree(tree_path, main_tree=settings.main_tree)
    plugins = load_plugins()
    trial_id, world, seed = spec.trial_id, spec.world, spec.seed
    out = Path(out_dir) if out_dir is not None else None
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
    context, session = open_trial(world, pose=spec.pose, seed=seed, object_label=spec.object_label, gui=gui,
                                  detector=settings.detector, detector_params=dict(settings.detector_params),
                                  camera_size=settings.camera_size)
    observer = _Observer(session)
    try:
        from capermoma_bt.faults import install_faults

        observer.faults = install_faults(settings.faults, session=session, context=context, seed=seed)
        detector_info = describe_detector(settings.detector, session.world.target_label,
                                          dict(settings.detector_params))
        try:
            oracle = oracle_bound_for(session) if oracle_bound else {}
        except (Exception, WallClockGuard) as exc:  # noqa: BLE001 - the bound is a comparison, never a reason to lose a trial
            oracle = {"oracle_error": f"{type(exc).__name__}: {exc}"}
        built = build_tree(doc, plugins.catalog(), plugins.skill_classes(), context, external=dict(settings.external) or None)
        if observer.faults is not None:
            observer.faults.install_tree(built)
        session.robot.camera_frame()  # the first frame and scan arrive before the first tick
        session.robot.laser_scan()
        log_path = out / f"{trial_id}.ticklog.jsonl" if out is not None else None
        header = {"seed": seed, "world": str(world), "pose": spec.pose, "object": spec.object_label,
                  "variant": spec.variant, "tree": str(tree_path), "options": settings.to_options(),
                  "run_command": run_command(spec)}
        view = make_view(viz, console=console, watch=watch) if console is not None else make_view(viz, watch=watch)
        result = run_built(built, observer, tick_rate_hz=settings.tick_rate_hz, max_sim_time=settings.max_sim_time,
                           view=view, log_path=log_path, watch=watch, hooks=plugins.hooks, header=header, speed=speed,
                           context=context)
        outcome, reason, metrics = judge(built, result, observer, context)
        metrics.update(oracle)
        metrics.update(detector_info)
        metrics["trajectory_sha256"] = observer.trajectory_sha256()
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
        trial = TrialResult(spec=spec, outcome=outcome, failure_reason=reason, stages=stages,
                            wall_s=time.perf_counter() - wall0, metrics=metrics, artefacts=artefacts,
                            run_command=run_command(spec))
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
    from capermoma_bt.framework.registry import load_group
    from capermoma_bt.perception.detection import Detector

    entries = load_group("capermoma_bt.detectors", Detector)
    if name not in entries:
        raise UserError(f"detector '{name}' is not installed (installed: {', '.join(sorted(entries)) or 'none'})")
    detector = entries[name].obj(labels=[label], **dict(params or {}))
    return {"detector": name, "detector_weights_sha256": "", **detector.provenance()}


def run_trial_spec(spec: TrialSpec, artefact_dir: str | Path) -> TrialResult:
    """The trial function of campaigns: run ``spec`` and put its files in ``artefact_dir``."""
    try:
        return run_spec(spec, artefact_dir, write_csv=False)
    except WallClockGuard as guard:  # not the seed's doing: an error, which --resume runs again
        return TrialResult(spec=spec, outcome="error", failure_reason=f"timeout: wall-clock guard: {guard.reason}",
                           run_command=run_command(spec))
    except Exception as exc:  # noqa: BLE001 - a crash is the trial's result, the campaign goes on
        return TrialResult(spec=spec, outcome="error", failure_reason=f"crash: {type(exc).__name__}: {exc}",
                           traceback=traceback.format_exc())


# ------------------------------------------------------------------------------------------------
# the picture
# ------------------------------------------------------------------------------------------------

def draw_trial_map(path: Path, context, observer: _Observer, title: str = "") -> None:
    """Top-down PNG: the occupancy grid the robot built, its path, the target (estimate and truth)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    model = context.services.get("world_model")
    fig, ax = plt.subplots(figsize=(7, 7), dpi=110)
    if model is not None:
        grid = model.grid
        img = np.full(grid.shape, 0.5)
        img[grid.free()] = 1.0
        img[grid.occupied()] = 0.0
        x0, y0 = grid.origin
        h, w = grid.shape
        ax.imshow(img, origin="lower", cmap="gray", vmin=0, vmax=1,
                  extent=(x0, x0 + w * grid.resolution, y0, y0 + h * grid.resolution), interpolation="nearest")
    if observer.path:
        pts = np.array(observer.path)
        ax.plot(pts[:, 0], pts[:, 1], "-", color="tab:blue", lw=1.5, label="robot path")
        ax.plot(pts[0, 0], pts[0, 1], "o", color="tab:blue", ms=7, label="start")
    gt = observer.session.world.ground_truth
    pos, _ = gt.target_start_pose()
    ax.plot(pos[0], pos[1], "*", color="tab:red", ms=14, label=f"target at the start ({gt.target_label}, truth)")
    end, _ = gt.pose(gt.target_name)
    if np.linalg.norm(np.asarray(end[:2]) - np.asarray(pos[:2])) > 0.05:
        ax.plot(end[0], end[1], "o", mfc="none", mec="tab:red", ms=12, mew=2, label="target at the end (truth)")
    if model is not None and model.target_estimate is not None:
        est = model.target_estimate
        ax.plot(est[0], est[1], "x", color="tab:orange", ms=10, mew=2, label="target estimate")
    place = observer.session.world.place_target
    if place:
        cx, cy = np.asarray(place["center"], float)[:2]
        sx, sy = np.asarray(place["size"], float)[:2]
        ax.add_patch(plt.Rectangle((cx - sx / 2, cy - sy / 2), sx, sy, fill=False, ec="tab:green", lw=1.5,
                                   label="place region"))
    if observer.path:
        pts = np.array(observer.path)
        lo = np.minimum(pts[:, :2].min(axis=0), pos[:2]) - 2.0
        hi = np.maximum(pts[:, :2].max(axis=0), pos[:2]) + 2.0
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title, fontsize=9)
    ax.legend(loc="upper right", fontsize=7)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


# ------------------------------------------------------------------------------------------------
# the oracle's lower bound (issue 6, item 4)
# ------------------------------------------------------------------------------------------------

def ground_truth_grid(spec, resolution: float = 0.05, margin: float = 1.0):
    """The world file's walls and tables rasterised: (occupied (H, W) bool, origin (x0, y0))."""
    import cv2

    xmin, ymin, xmax, ymax = spec.bounds()
    x0, y0 = xmin - margin, ymin - margin
    w = int(math.ceil((xmax - xmin + 2 * margin) / resolution))
    h = int(math.ceil((ymax - ymin + 2 * margin) / resolution))
    img = np.zeros((h, w), np.uint8)

    def fill(corners: np.ndarray) -> None:
        px = np.round((corners - [x0, y0]) / resolution).astype(np.int32)
        cv2.fillPoly(img, [px.reshape(-1, 1, 2)], 1)

    for wall in spec.walls:
        for a, b in wall.segments():
            d = b - a
            n = np.array([-d[1], d[0]]) / max(np.linalg.norm(d), 1e-9) * wall.thickness / 2
            fill(np.array([a + n, b + n, b - n, a - n]))
    for table in spec.tables:
        hx, hy = table.size[0] / 2, table.size[1] / 2
        corners = np.array([table.to_world(c) for c in ((-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy))])
        fill(corners)
    return img.astype(bool), (x0, y0)


def oracle_bound_for(session) -> dict[str, Any]:
    """The oracle's time for this trial: it knows the target's true pose from the start.

    Its grasp candidates are top and side grasps at the target's true position; the reachability
    map places the base for them on the true map; the path is planned on the true map inflated by
    the robot radius, driven at the base limits (turning while driving), and the arm moves
    at its joint limits from the start posture to the grasp, then lifts 5 cm.
    """
    from capermoma_bt.experiments.oracle import OracleCandidate, oracle_lower_bound
    from capermoma_bt.grasping.candidates import GraspCandidate
    from capermoma_bt.mapping.occupancy import inflate_mask
    from capermoma_bt.reachability.placement import place_base
    from capermoma_bt.reachability import default_map
    from capermoma_bt.robot import hsrb_model

    spec = session.world.spec
    occupied, origin = ground_truth_grid(spec)
    gt = session.world.ground_truth
    target, _ = gt.target_start_pose()
    target = np.asarray(target, float)
    grasps = []
    for k in range(8):  # top grasps, closing axis turned in 45 degree steps
        yaw = k * math.pi / 4
        pose = np.eye(4)
        closing = np.array([math.cos(yaw), math.sin(yaw), 0.0])
        approach = np.array([0.0, 0.0, -1.0])
        pose[:3, 1], pose[:3, 2] = closing, approach
        pose[:3, 0] = np.cross(closing, approach)
        pose[:3, 3] = target + np.array([0, 0, 0.06])
        grasps.append(GraspCandidate(pose, 0.08, 1.0, approach, 1.0, {}))
    for k in range(8):  # side grasps from eight directions
        yaw = k * math.pi / 4
        approach = np.array([math.cos(yaw), math.sin(yaw), 0.0])
        closing = np.array([-math.sin(yaw), math.cos(yaw), 0.0])
        pose = np.eye(4)
        pose[:3, 1], pose[:3, 2] = closing, approach
        pose[:3, 0] = np.cross(closing, approach)
        pose[:3, 3] = target - 0.06 * approach
        grasps.append(GraspCandidate(pose, 0.08, 1.0, approach, 1.0, {}))
    start = session.world.resolved.start
    placement = place_base(grasps, default_map(), occupied, 0.05, origin, (start[0], start[1]), target_xyz=target)
    ranked = list(placement.ranked) or ([placement.best] if placement.best is not None else [])
    if not ranked:
        return {"oracle_error": f"no placement: {placement.reason}"}
    # the robot's radius is the hard limit (the inflation is a preference): a lower bound uses that
    blocked = inflate_mask(occupied, hsrb_model.NAV_ROBOT_RADIUS + 0.02, 0.05)
    candidates = [OracleCandidate((c.base.x, c.base.y, c.base.theta), c.arm_seed) for c in ranked[:5]]
    stow = {j: v for j, v in session.robot.joint_positions().items() if j in hsrb_model.ARM_JOINTS}
    bound = oracle_lower_bound(blocked=blocked, resolution=0.05, origin_xy=origin, start_pose=tuple(start),
                               candidates=candidates, stow_q=stow, lift_m=0.05, rotate_while_driving=True)
    if bound is None:
        return {"oracle_error": "no candidate base pose is reachable on the true map"}
    return {k: round(v, 3) if isinstance(v, float) else v for k, v in bound.to_metrics().items()}
