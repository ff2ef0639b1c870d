"""End-to-end driver for the manipulation pipeline: run a tree on worlds and poses, one table row per trial.

    .venv/bin/python scripts/try_grasp.py trees/capermoma.xml --world scenario1 --pose 0
    .venv/bin/python scripts/try_grasp.py trees/capermoma.xml --world scenario1 scenario2 --pose 0 1 2 3 4 --out /tmp/runs

Each trial goes through :func:`capermoma_bt.experiments.trial.run_trial`, which judges it on the
simulator's ground truth (read there for the metrics only, never by a skill): ``lifted`` = the
target was lifted >= 5 cm between the fingers at some time (the thesis' criterion), ``placed`` = it
rests in the world's place region at the end. Printed per trial (a Markdown row): both, the sim
seconds per stage (each tick goes to the most advanced stage among the RUNNING skills), the compute
and wall seconds, and every failure the tree recorded on the way (the tick log's ``failures``),
recovered from or not. A summary line closes the table.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

from capermoma_bt.experiments.trial import run_trial

STAGES = ("exploration", "mapping", "placement", "navigation", "grasp", "place")


def recorded_failures(tick_log: str | None, width: int = 110) -> list[str]:
    """Every failure in a tick log, as 'Node: reason' (shortened), in order."""
    out: list[str] = []
    if not tick_log or not Path(tick_log).is_file():
        return out
    with open(tick_log) as fh:
        for line in fh:
            rec = json.loads(line)
            for f in rec.get("failures") or ():
                out.append(f"{str(f.get('node', '?')).split('/')[-1]}: {str(f.get('reason', ''))[:width]}")
    return out


def run_one(tree: str, world: str, pose: int, seed: int, max_sim_time: float, out_dir: Path) -> dict:
    trial = run_trial(
        tree,
        world,
        pose=pose,
        seed=seed,
        out_dir=out_dir,
        max_sim_time=max_sim_time,
        write_csv=False,
        oracle_bound=False,
    )
    m = trial.metrics
    return {
        "world": world,
        "pose": pose,
        "seed": seed,
        "outcome": trial.outcome,
        "reason": trial.failure_reason,
        "lifted": bool(m.get("grasped")),
        "placed": m.get("placed"),
        "place_failure": m.get("place_failure", ""),
        "sim_s": round(trial.total.sim_s, 1),
        "compute_s": round(trial.total.compute_s, 1),
        "wall_s": round(trial.wall_s, 1),
        "sim_stage": {k: round(trial.stage(k).sim_s, 1) for k in STAGES},
        "failures": recorded_failures(trial.artefacts.get("tick_log")),
        "base_contacts": m.get("base_contacts"),
    }


def row_markdown(r: dict) -> str:
    yes = {True: "yes", False: "**no**", None: "-"}
    st = r["sim_stage"]
    fails = "; ".join(r["failures"]) or "-"
    return (
        f"| {r['world']} | {r['pose']} | {yes[r['lifted']]} | {yes[r['placed']]} | {r['sim_s']} | "
        + " | ".join(str(st[k]) for k in STAGES)
        + f" | {r['compute_s']} | {r['wall_s']} | {fails} |"
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("tree")
    ap.add_argument("--world", nargs="+", default=["scenario1"])
    ap.add_argument("--pose", nargs="+", type=int, default=[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--max-sim-time", type=float, default=400.0)
    ap.add_argument("--out", help="folder for the trials' files (default: a temporary one)")
    ap.add_argument("--json", help="append the results to this JSON-lines file")
    args = ap.parse_args(argv)
    out = Path(args.out) if args.out else Path(tempfile.mkdtemp(prefix="try_grasp_"))
    print(
        "| world | pose | lifted | placed | total sim s | " + " | ".join(STAGES) + " | compute s | wall s | "
        "failures recorded |"
    )
    print("|" + "---|" * (len(STAGES) + 8))
    rows = []
    for world in args.world:
        for pose in args.pose:
            r = run_one(args.tree, world, pose, args.seed, args.max_sim_time, out)
            rows.append(r)
            print(row_markdown(r), flush=True)
            if args.json:
                with open(args.json, "a") as fh:
                    fh.write(json.dumps(r) + "\n")
    lifted = sum(r["lifted"] for r in rows)
    placed = sum(bool(r["placed"]) for r in rows)
    print(f"\n{lifted}/{len(rows)} lifted, {placed}/{len(rows)} placed; files in {out}")
    return 0 if lifted == len(rows) else 1


if __name__ == "__main__":
    sys.exit(main())
