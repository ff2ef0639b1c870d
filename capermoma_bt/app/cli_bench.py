"""``capermoma bench`` (experiment campaigns) and ``capermoma report`` (tables and figures)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from capermoma_bt import cli_args
from capermoma_bt.errors import UserError
from capermoma_bt.experiments import campaigns
from capermoma_bt.experiments.executors import DEFAULT_TRIAL_FN
from capermoma_bt.experiments.settings import DEFAULT_DETECTOR
from capermoma_bt.faults import canonical, parse_faults
from capermoma_bt.lazy_modules import lazy_module
from capermoma_bt.robot.sensing import DEFAULT_SENSING, parse_sensing
from capermoma_bt.robot.sensing import STEPS as SENSING_STEPS

# the report draws with matplotlib, the runner draws progress bars: imported when they work, not for --help
report = lazy_module("capermoma_bt.experiments.report", cache=False)
runner = lazy_module("capermoma_bt.experiments.campaign", cache=False)
speed = lazy_module("capermoma_bt.experiments.speed", cache=False)

#: Not a campaign: ``bench speed`` profiles exp1's pose-0 trials one at a time (docs/architecture.md).
SPEED = "speed"


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``bench`` and ``report`` to the ``capermoma`` command."""
    bench = subparsers.add_parser(
        "bench",
        help="run an experiment campaign (the thesis' Experiments 1-3, or random layouts)",
        description="Run a campaign of trials in parallel. Each finished trial is written at once to "
        "OUT/CAMPAIGN/trials/<trial_id>.json; a killed campaign continues with --resume. "
        "Writes OUT/CAMPAIGN/results.csv and OUT/CAMPAIGN/REPORT.md at the end.",
    )
    bench.add_argument(
        "campaign",
        choices=(*campaigns.campaign_names(), SPEED),
        help=f"{campaigns.campaign_help()}; {SPEED}: where the wall time goes: exp1's pose-0 trial of every "
        "scenario, one at a time, profiled per component, with the real-time factor (OUT/speed/speed.json, speed.md)",
    )
    bench.add_argument(
        "--trials",
        type=cli_args.number(minimum=1, integer=True),
        metavar="N",
        help="repetitions of each configuration (exp1-3, faults; default 1) or layouts (random, default "
        f"{campaigns.DEFAULT_RANDOM_TRIALS}; generated: worlds, default 10)",
    )
    bench.add_argument(
        "--workers",
        type=cli_args.number(minimum=1, maximum=1024, integer=True),
        default=2,
        metavar="N",
        help="trials at once (default 2)",
    )
    bench.add_argument(
        "--backend",
        choices=("local", "ray"),
        default="local",
        help="local processes (default) or Ray tasks (pip install 'capermoma-bt[ray]')",
    )
    bench.add_argument("--ray-address", metavar="ADDR", help="Ray cluster to join (default: start or join a local Ray)")
    bench.add_argument(
        "--out",
        type=Path,
        default=Path("results"),
        metavar="DIR",
        help="results root; the campaign goes to DIR/CAMPAIGN (default results)",
    )
    bench.add_argument("--resume", action="store_true", help="continue a campaign: skip trials already written")
    bench.add_argument(
        "--retry-errors",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="with --resume: run the trials whose outcome is error again (default); --no-retry-errors keeps them",
    )
    bench.add_argument(
        "--seed",
        type=cli_args.seed,
        default=0,
        metavar="S",
        help="campaign seed (default 0); generated: the first world seed",
    )
    bench.add_argument(
        "--wall-budget",
        type=cli_args.number(above=0.0),
        metavar="SEC",
        help="kill a trial after this many wall-clock seconds and record it as a timeout",
    )
    bench.add_argument(
        "--sim-budget",
        type=cli_args.number(above=0.0),
        metavar="SEC",
        help="simulated seconds a trial may use before it fails as a timeout (passed to the "
        "trial as options['sim_budget_s']; default: the trial function's)",
    )
    bench.add_argument(
        "--detector",
        default=None,
        metavar="NAME",
        help=f"detector plugin the trials use (default {DEFAULT_DETECTOR}; also learned, color; see capermoma plugins list)",
    )
    bench.add_argument(
        "--faults",
        default=None,
        metavar="SPEC",
        help="faults every trial injects, e.g. 'detector_miss:p=0.3,wheel_slip' (docs/faults.md); "
        "with the faults campaign: the faults it runs one by one (default: all of them)",
    )
    bench.add_argument(
        "--sensing",
        default=None,
        metavar="SPEC",
        help=f"the realism steps of sensing and actuation every trial uses, e.g. 'honest' or 'ideal,odometry' "
        f"(default {DEFAULT_SENSING}; steps: {', '.join(SENSING_STEPS)}; see docs/robot.md)",
    )
    bench.add_argument(
        "--trial-fn",
        default=DEFAULT_TRIAL_FN,
        metavar="MODULE:FUNCTION",
        help="the function that runs one trial (default %(default)s)",
    )
    cli_args.add_no_progress_option(bench)
    bench.add_argument("--no-report", action="store_true", help="do not write REPORT.md at the end")
    bench.set_defaults(func=bench_command)

    report = subparsers.add_parser(
        "report",
        help="write a Markdown report with tables and figures from campaign results",
        description="Tables (stage times mean ± std, outcomes, ours beside the thesis and the oracle) and "
        "figures from OUT/CAMPAIGN (one campaign) or OUT (all campaigns under it).",
    )
    report.add_argument("dir", type=Path, metavar="DIR", help="a campaign directory or a results root")
    report.add_argument(
        "--out",
        type=Path,
        metavar="REPORT.md",
        help="where the report goes (default DIR/REPORT.md); figures go to figures/ beside it",
    )
    report.add_argument(
        "--results-md",
        type=Path,
        metavar="FILE",
        help="also regenerate the results section of FILE (docs/results.md) with the commit hash",
    )
    report.set_defaults(func=report_command)


def bench_command(args: argparse.Namespace) -> int:
    """Run a campaign; exit 0 when every trial has a result (successful or not)."""
    if args.ray_address is not None and args.backend != "ray":
        raise UserError(f"--ray-address {args.ray_address} needs --backend ray (the local backend runs no Ray)")
    cli_args.check_out_dir(args.out, "--out")
    if (args.out / args.campaign).exists():
        cli_args.check_out_dir(args.out / args.campaign, "--out")
    options = {}
    if args.sim_budget is not None:
        options["sim_budget_s"] = args.sim_budget
    if args.detector is not None:
        options["detector"] = args.detector
    if args.faults is not None:
        faults = canonical(parse_faults(args.faults, where="--faults"))
        if faults:
            options["faults"] = faults
    # recorded in every trial's spec, named or not (the default is honest; ``--sensing ideal`` the ablation)
    options["sensing"] = parse_sensing(args.sensing if args.sensing is not None else DEFAULT_SENSING).canonical()
    if args.campaign == SPEED:
        return _speed_command(args, options)
    out_dir = args.out / args.campaign
    include_reference = True
    if args.campaign == "exp2":
        # The full tree on scenario 2 is exp1's trials with the same seeds; run it only when exp1 lacks them.
        reference = [
            s
            for s in campaigns.build_campaign(
                "exp1", trials=args.trials, seed=args.seed, resolve_tree=campaigns.default_resolve_tree, options=options
            )
            if s.world == "scenario2"
        ]
        include_reference = not runner.reference_in(args.out / "exp1", reference)
    specs = campaigns.build_campaign(
        args.campaign,
        trials=args.trials,
        seed=args.seed,
        resolve_tree=campaigns.default_resolve_tree,
        include_reference=include_reference,
        options=options,
        worlds_dir=out_dir / "worlds" if args.campaign == "generated" else None,
    )
    if args.campaign == "exp2" and not include_reference:
        print(f"exp2: the full system's scenario-2 trials are taken from {args.out / 'exp1'}", file=sys.stderr)
    summary = runner.run_campaign(
        specs,
        args.trial_fn,
        out_dir,
        workers=args.workers,
        backend=args.backend,
        resume=args.resume,
        progress=not args.no_progress,
        wall_budget_s=args.wall_budget,
        ray_address=args.ray_address,
        retry_errors=args.retry_errors,
    )
    print(summary.line())
    for result in summary.results:  # what did not succeed, and how to run it again on its own
        if result.outcome != "success":
            print(f"  {result.spec.trial_id}: {result.outcome}: {result.failure_reason}")
            if result.run_command:
                print(f"    {result.run_command}")
    print(f"CSV: {summary.csv_path} (column run_command: the capermoma run line of each trial)")
    if not args.no_report:
        print(f"report: {report.write_report(out_dir)}")
    return 0


def _speed_command(args: argparse.Namespace, options: dict) -> int:
    """``bench speed``: profile the speed trials in this process, one after the other."""
    if (
        args.trials is not None
        or args.resume
        or args.backend != "local"
        or args.trial_fn != DEFAULT_TRIAL_FN
        or args.wall_budget is not None
    ):
        raise UserError(
            "bench speed runs its fixed trials itself, one at a time: leave out --trials, --resume, --backend, "
            "--trial-fn and --wall-budget"
        )
    specs = speed.speed_specs(seed=args.seed, options=options)
    progress = None if args.no_progress else (lambda line: print(line, flush=True))
    json_path, md_path = speed.run_speed(args.out, specs, commit=report.git_commit(), progress=progress)
    print(f"profile: {json_path} and {md_path}")
    return 0


def report_command(args: argparse.Namespace) -> int:
    """Write the report (and, if asked, the results section of docs/results.md)."""
    if not args.dir.exists():
        raise UserError(f"{args.dir}: no such folder; give a campaign folder such as results/exp1")
    if args.out is not None:
        cli_args.check_out_file(args.out, "--out")
    else:
        cli_args.check_out_dir(args.dir if args.dir.is_dir() else args.dir.parent, "DIR")
    if args.results_md is not None:
        cli_args.check_out_file(args.results_md, "--results-md")
    print(f"report: {report.write_report(args.dir, args.out)}")
    if args.results_md is not None:
        print(f"results: {report.write_results_md(args.dir, args.results_md)}")
    return 0
