"""``capermoma run TREE``, ``capermoma demo`` and ``capermoma replay LOG``.

Exit codes: 0 the task succeeded, 1 it did not (FAILURE, TIMEOUT, ERROR), 2 bad input (a bad tree
file, flag or plugin: one line on stderr, nothing ticked).
"""

from __future__ import annotations

import argparse
import datetime as _dt
import importlib.metadata as metadata
import json
import sys
import warnings
from pathlib import Path
from typing import Any

from capermoma_bt import cli_args
from capermoma_bt.app.cli_plugins import print_plugin_warnings
from capermoma_bt.app.cli_tree import external_entries
from capermoma_bt.app.sessions import standin_context, world_context
from capermoma_bt.errors import UserError, did_you_mean
from capermoma_bt.experiments.results import TrialSpec
from capermoma_bt.experiments.settings import (
    DEFAULT_CAMERA_SIZE,
    DEFAULT_DETECTOR,
    DEFAULT_MAX_SIM_TIME,
    DEFAULT_TICK_RATE_HZ,
    resolve_tree,
)
from capermoma_bt.faults import canonical, parse_faults
from capermoma_bt.framework import runner
from capermoma_bt.framework.context import SkillContext
from capermoma_bt.framework.registry import DETECTORS_GROUP, PluginLoadWarning, load_plugins
from capermoma_bt.framework.replay import replay
from capermoma_bt.framework.treefile import load_tree
from capermoma_bt.framework.viz import VIEWS
from capermoma_bt.lazy_modules import lazy_module
from capermoma_bt.robot.sensing import DEFAULT_SENSING, parse_sensing
from capermoma_bt.robot.sensing import STEPS as SENSING_STEPS

# the trial runner stands on the simulator: imported when a --world run starts, not for --help
trial = lazy_module("capermoma_bt.experiments.trial", cache=False)

#: The demonstration tree, in the project's trees/ folder.
DEMO_TREE = Path(__file__).resolve().parents[2] / "trees" / "demo.xml"
#: The demo's world and tree (``make demo``).
DEMO_WORLD = "scenario2"
DEMO_PIPELINE = "capermoma"
#: How much faster than real time the demo's live view runs (the patrol takes about a minute of sim time).
DEMO_SPEED = 4.0
#: The sim-time budget of a run on the stand-in robot (no --world); a --world run takes the trials' default.
STANDIN_MAX_SIM_TIME = 600.0


#: The longest sim-time budget a run takes (a day); a longer one is a typo.
MAX_SIM_TIME = 86400.0
#: The fastest tick rate (ticks per sim second) a run takes.
MAX_TICK_RATE = 1000.0


def _add_view_args(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--viz",
        choices=VIEWS,
        default=None,
        help="terminal view: live (redraw the tree every tick), changes (one line per "
        "status change), none; default: live on a terminal, changes otherwise",
    )
    parser.add_argument(
        "--watch",
        metavar="K,...",
        default="",
        help="blackboard keys to show (root keys by name, scoped ones as /Path/key)",
    )
    parser.add_argument(
        "--speed",
        type=cli_args.number(minimum=0.0),
        default=None,
        metavar="X",
        help="sim time runs X times faster than wall time (0: as fast as possible; default 1 with --viz live, else 0)",
    )


def _add_run_args(parser: argparse.ArgumentParser) -> None:
    # the trials' defaults (experiments.settings) are decided in one place for `run --world` and `bench` alike
    _add_view_args(parser)
    parser.add_argument("--log", metavar="PATH", help="tick log to write (default: OUT/<tree>-seed<S>-<time>.jsonl)")
    parser.add_argument("--out", metavar="DIR", default="runs", help="folder for the run's files (default runs/)")
    parser.add_argument(
        "--seed", type=cli_args.seed, default=0, help=f"random seed of the run, 0..{cli_args.MAX_SEED} (default 0)"
    )
    parser.add_argument(
        "--max-sim-time",
        type=cli_args.number(above=0.0, maximum=MAX_SIM_TIME),
        default=None,
        metavar="S",
        help="sim-time budget in seconds; then the tree is halted (default: with --world "
        f"{DEFAULT_MAX_SIM_TIME:g}, as in a campaign; else {STANDIN_MAX_SIM_TIME:g})",
    )
    parser.add_argument(
        "--tick-rate",
        type=cli_args.number(above=0.0, maximum=MAX_TICK_RATE),
        default=None,
        metavar="HZ",
        help=f"ticks per second of sim time (default {DEFAULT_TICK_RATE_HZ:g})",
    )
    parser.add_argument(
        "--world",
        metavar="W",
        help="run in the PyBullet simulator in world W (default: the stand-in robot, no simulator)",
    )
    parser.add_argument("--gui", action="store_true", help="with --world: open PyBullet's window")
    cli_args.add_pose_option(
        parser, text="with --world: the target's pose, counted from 0 (default 0; the thesis' pose K+1)"
    )
    cli_args.add_object_option(
        parser, text="with --world: the target object (default: the world's; e.g. mustard_bottle)"
    )
    parser.add_argument(
        "--detector",
        metavar="NAME",
        default=None,
        help=f"with --world: the detector plugin (default {DEFAULT_DETECTOR}; also learned, color; see capermoma plugins list)",
    )
    parser.add_argument(
        "--detector-params",
        metavar="JSON",
        default=None,
        help="with --world: the detector's parameters as a JSON object (e.g. '{\"miss_rate\": 0.2}')",
    )
    parser.add_argument(
        "--camera",
        metavar="WxH",
        default=None,
        help=f"with --world: the head camera's resolution (default {DEFAULT_CAMERA_SIZE[0]}x{DEFAULT_CAMERA_SIZE[1]})",
    )
    parser.add_argument(
        "--faults",
        metavar="SPEC",
        default=None,
        help="with --world: faults to inject, e.g. 'detector_miss:p=0.3,depth_noise:scale=3' "
        "(NAME[:KEY=VALUE...], comma-separated; see docs/faults.md)",
    )
    parser.add_argument(
        "--sensing",
        metavar="SPEC",
        default=None,
        help=f"with --world: the realism steps of sensing and actuation, e.g. 'honest' or 'ideal,odometry' "
        f"(default {DEFAULT_SENSING}; steps: {', '.join(SENSING_STEPS)}; see docs/robot.md)",
    )
    parser.add_argument(
        "--main-tree",
        metavar="NAME",
        default=None,
        help="the BehaviorTree to execute (default: the file's main_tree_to_execute, or its only tree)",
    )
    parser.add_argument(
        "--set",
        metavar="KEY=VALUE",
        action="append",
        default=[],
        dest="set_entries",
        help="set root blackboard entry KEY before the first tick (repeatable); the ports that "
        "read {KEY} convert VALUE to their types, checked before anything ticks",
    )


def register(subparsers: argparse._SubParsersAction) -> None:
    run = subparsers.add_parser(
        "run",
        help="run a tree file (XML or YAML)",
        description="Validate and run a tree; exit 0 success, 1 task failed, 2 bad input.",
    )
    run.add_argument("tree", metavar="TREE", help="tree file (.xml BehaviorTree.CPP v4, or .yaml)")
    _add_run_args(run)
    run.set_defaults(func=cmd_run)

    demo = subparsers.add_parser("demo", **cli_args.doc_help(cmd_demo))
    _add_run_args(demo)
    demo.add_argument("--standin", action="store_true", help="run trees/demo.xml on the stand-in robot (no simulator)")
    demo.set_defaults(func=cmd_demo, tree=None)

    rep = subparsers.add_parser("replay", help="play a tick log again in the terminal view")
    rep.add_argument("log", metavar="LOG", help="a tick log written by 'capermoma run'")
    _add_view_args(rep)
    rep.set_defaults(func=cmd_replay)


def _view_kind(args: argparse.Namespace) -> str:
    if args.viz:
        return args.viz
    return "live" if sys.stdout.isatty() else "changes"


def _speed(args: argparse.Namespace, viz: str, live_default: float = 1.0) -> float:
    if args.speed is not None:
        return args.speed
    return live_default if viz == "live" else 0.0


def _watch(args: argparse.Namespace) -> list[str]:
    return [k.strip() for k in (args.watch or "").split(",") if k.strip()]


def make_context(args: argparse.Namespace) -> tuple[SkillContext, Any]:
    """The context skills get and the simulation the runner steps, from the command line.

    Without ``--world``: the stand-in robot (kinematic, no simulator). With ``--world W``: the
    PyBullet session of :func:`capermoma_bt.sim.session.open_session` (world W, the run's seed,
    ``--gui``); the session is the simulation the runner steps and the context's clock
    (:mod:`capermoma_bt.app.sessions`).
    """
    world = getattr(args, "world", None)
    if world:
        return world_context(world, seed=args.seed, gui=bool(getattr(args, "gui", False)))
    return standin_context(seed=args.seed)


def check_outputs(args: argparse.Namespace) -> None:
    """Refuse a bad ``--out`` or ``--log`` before anything runs (or is overwritten)."""
    cli_args.check_out_dir(args.out, "--out")
    if args.log is not None:
        if args.world is not None:
            raise UserError(
                "--log is for runs on the stand-in robot; with --world the trial writes its tick log "
                "into --out (OUT/run.ticklog.jsonl): drop --log"
            )
        cli_args.check_out_file(args.log, "--log")
    if args.world is None:
        for flag, value in (
            ("--gui", args.gui or None),
            ("--object", args.object),
            ("--pose", args.pose or None),
            ("--faults", getattr(args, "faults", None)),
            ("--sensing", getattr(args, "sensing", None)),
        ):
            if value is not None:
                raise UserError(f"{flag} needs --world (the stand-in robot has no scene); add --world W or drop {flag}")


def _log_path(args: argparse.Namespace, tree: Path) -> Path:
    if args.log:
        return Path(args.log)
    stamp = _dt.datetime.now().strftime("%Y%m%d-%H%M%S")
    return Path(args.out) / f"{tree.stem}-seed{args.seed}-{stamp}.ticklog.jsonl"


def run_file(args: argparse.Namespace, tree: Path, *, live_speed: float = 1.0) -> int:
    doc = load_tree(tree, main_tree=getattr(args, "main_tree", None))
    external = external_entries(getattr(args, "set_entries", []) or [])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", PluginLoadWarning)
        plugins = load_plugins()
    print_plugin_warnings(caught)
    viz = _view_kind(args)
    speed = _speed(args, viz, live_speed)
    context, sim = make_context(args)
    log_path = _log_path(args, tree)
    try:
        result = runner.run_tree(
            doc,
            context,
            sim,
            plugins=plugins,
            tick_rate_hz=args.tick_rate if args.tick_rate is not None else DEFAULT_TICK_RATE_HZ,
            max_sim_time=args.max_sim_time if args.max_sim_time is not None else STANDIN_MAX_SIM_TIME,
            viz=viz,
            log_path=log_path,
            watch=_watch(args),
            seed=args.seed,
            speed=speed,
            external=external or None,
        )
    finally:
        close = getattr(sim, "close", None)
        if callable(close):
            close()
    print(f"tick log: {log_path}  (replay: capermoma replay {log_path})")
    return result.exit_code


def check_detector(name: str) -> None:
    """Refuse a ``--detector`` that no installed plugin provides (by entry-point name; nothing is imported)."""
    installed = {ep.name for ep in metadata.entry_points(group=DETECTORS_GROUP)}
    if name not in installed:
        raise UserError(
            f"--detector {name!r}: no installed detector plugin has that name; "
            f"{did_you_mean(name, installed, listing='installed:')} (see 'capermoma plugins list "
            f"--group {DETECTORS_GROUP}')"
        )


def trial_options(args: argparse.Namespace) -> dict[str, Any]:
    """The trial options (``TrialSpec.options``) that the run's flags ask for; unset flags are left out.

    A campaign's specs hold the same options, and both are read by
    :meth:`~capermoma_bt.experiments.trial.TrialSettings.from_options`, which holds the defaults:
    so ``capermoma run --world`` and ``capermoma bench`` build one trial from one seed.
    """
    options: dict[str, Any] = {}
    if args.detector is not None:
        check_detector(args.detector)
        options["detector"] = args.detector
    if args.detector_params is not None:
        try:
            params = json.loads(args.detector_params)
        except json.JSONDecodeError as err:
            raise UserError(
                f"--detector-params: not JSON ({err.msg} at column {err.colno}); "
                "give an object such as '{\"miss_rate\": 0.2}'"
            ) from None
        if not isinstance(params, dict):
            raise UserError("--detector-params must be a JSON object such as '{\"miss_rate\": 0.2}'")
        options["detector_params"] = params
    if args.max_sim_time is not None:
        options["sim_budget_s"] = args.max_sim_time
    if args.tick_rate is not None:
        options["tick_rate_hz"] = args.tick_rate
    if args.camera is not None:
        w, sep, h = args.camera.lower().partition("x")
        if not (sep and w.isdigit() and h.isdigit()):
            raise UserError(f"--camera must be WIDTHxHEIGHT in pixels such as 160x120, not {args.camera!r}")
        options["camera_size"] = [int(w), int(h)]
    if getattr(args, "main_tree", None):
        options["main_tree"] = args.main_tree
    if getattr(args, "faults", None) is not None:
        faults = canonical(parse_faults(args.faults, where="--faults"))
        if faults:
            options["faults"] = faults
    if getattr(args, "sensing", None) is not None:
        options["sensing"] = parse_sensing(args.sensing).canonical()
    external = external_entries(getattr(args, "set_entries", []) or [])
    if external:
        options["external"] = dict(external)
    return options


def run_world_trial(args: argparse.Namespace, tree: Path, *, live_speed: float = 1.0) -> int:
    """One trial in the simulator: result JSON, tick log, map PNG and a CSV row under --out.

    The trial is built from a spec exactly as a campaign's (:func:`~capermoma_bt.experiments.trial.run_spec`).
    """
    object_label = args.object
    trial_id = f"{Path(str(args.world)).stem}-pose{args.pose}-{object_label or 'target'}-full-s{args.seed}"
    spec = TrialSpec(
        campaign="run",
        trial_id=trial_id,
        tree=str(tree),
        world=args.world,
        pose=args.pose,
        object_label=object_label,
        seed=args.seed,
        options=trial_options(args),
    )
    trial.validate_spec(spec)
    viz = _view_kind(args)
    speed = _speed(args, viz, live_speed)
    result = trial.run_spec(spec, args.out, viz=viz, watch=_watch(args), gui=bool(args.gui), speed=speed)
    total = result.total
    print(
        f"{result.outcome}{': ' + result.failure_reason if result.failure_reason else ''}  "
        f"total {total.total_s:.1f} s ({total.sim_s:.1f} s sim + {total.compute_s:.1f} s compute), "
        f"wall {result.wall_s:.1f} s"
    )
    for stage in ("exploration", "mapping", "placement", "navigation", "grasp", "place"):
        st = result.stages[stage]
        if st.total_s > 0:
            print(f"  {stage:<12} {st.total_s:7.2f} s  ({st.sim_s:.2f} sim + {st.compute_s:.2f} compute)")
    for name, path in sorted(result.artefacts.items()):
        print(f"  {name}: {path}")
    if "placed" in result.metrics:
        print(
            f"  placed: {'yes' if result.metrics['placed'] else 'no'}"
            + (f" ({result.metrics['place_failure']})" if result.metrics.get("place_failure") else "")
        )
    # the task: the grasp (the thesis' criterion) and, for a tree that places, the placing too
    return 0 if result.succeeded and result.metrics.get("placed", True) else 1


def cmd_run(args: argparse.Namespace) -> int:
    check_outputs(args)
    tree = Path(args.tree)
    if not tree.is_file():
        tree = resolve_tree(args.tree)
    if args.world:
        return run_world_trial(args, tree)
    return run_file(args, tree)


def cmd_demo(args: argparse.Namespace) -> int:
    """run one trial of the whole pipeline in scenario 2 with the live view

    Run trees/capermoma.xml on the simulated HSR in scenario 2 (pose 0) and say where the outputs are;
    --standin runs the framework's demonstration tree on the kinematic stand-in robot instead.
    """
    if not args.standin:
        args.world = args.world or DEMO_WORLD
    check_outputs(args)
    if args.standin:
        if not DEMO_TREE.is_file():
            raise UserError(f"{DEMO_TREE}: the demonstration tree is missing; reinstall from the repository")
        if not args.watch:
            args.watch = "mode,pose,grip_width"
        return run_file(args, DEMO_TREE, live_speed=DEMO_SPEED)
    args.world = args.world or DEMO_WORLD
    if not args.watch:
        args.watch = "target_point,support_height,grasp"
    tree = resolve_tree(DEMO_PIPELINE)
    print(f"demo: {tree.name} in {args.world}, pose {args.pose}, seed {args.seed}; outputs go to {args.out}/")
    return run_world_trial(args, tree, live_speed=DEMO_SPEED)


def cmd_replay(args: argparse.Namespace) -> int:
    viz = _view_kind(args)
    log = replay(args.log, viz=viz, speed=_speed(args, viz), watch=_watch(args))
    return 0 if log.end is not None else 1
