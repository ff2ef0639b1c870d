"""End-to-end driver for the manipulation pipeline: run a tree on a world and pose, report per stage.

    .venv/bin/python scripts/try_grasp.py trees/capermoma.xml --world scenario1 --pose 0
    .venv/bin/python scripts/try_grasp.py trees/capermoma.xml --world scenario1 scenario2 --pose 0 1 2 3 4 --json out.json

Prints, per trial: the outcome, whether the target was lifted / placed (simulator ground truth, read
here for the metrics only, never by a skill), the failures recorded, and the sim seconds per stage
(each tick's time goes to the most advanced stage among the skills RUNNING in it, as the experiments
attribute it) plus compute seconds per stage.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
import time
from pathlib import Path

import numpy as np

from capermoma_bt.framework.context import SkillContext
from capermoma_bt.framework.registry import load_plugins
from capermoma_bt.framework.runner import run_tree
from capermoma_bt.framework.treefile import load_tree
from capermoma_bt.sim.session import open_session

PRIORITY = ("place", "grasp", "navigation", "placement", "mapping", "exploration")


def node_ids(tree_path: str) -> dict[str, str]:
    """Node name -> node ID from an XML tree file (names default to IDs)."""
    text = Path(tree_path).read_text()
    out = {}
    for node_id, attrs in re.findall(r"<(\w+)([^>]*)>", text):
        m = re.search(r'\bname="([^"]+)"', attrs)
        out[m.group(1) if m else node_id] = node_id
    return out


def run_one(tree: str, world: str, pose: int, seed: int, max_sim_time: float, viz: str) -> dict:
    plugins = load_plugins()
    classes = plugins.skill_classes()
    ids = node_ids(tree)
    stage_of = {nid: getattr(cls, "stage", None) for nid, cls in classes.items()}
    s = open_session(world, pose=pose, seed=seed, camera_size=(320, 240))
    try:
        ctx = SkillContext(robot=s.robot, clock=s, rng=np.random.default_rng(seed), world=s.world,
                           params={"target_label": s.world.target_label, "place_target": s.world.place_target,
                                   "detector": "oracle"})
        t0 = time.perf_counter()
        result = run_tree(load_tree(tree), ctx, s, viz=viz, max_sim_time=max_sim_time, plugins=plugins)
        wall = time.perf_counter() - t0
        sim_stage = {k: 0.0 for k in PRIORITY}
        prev_t = 0.0
        for _, t, running in result.running_by_tick:
            stages = {stage_of.get(ids.get(p.split("/")[-1], p.split("/")[-1])) for p in running}
            dt = t - prev_t
            prev_t = t
            for st in PRIORITY:
                if st in stages:
                    sim_stage[st] += dt
                    break
        comp_stage = {k: 0.0 for k in PRIORITY}
        for nid, sec in result.compute_time_by_skill.items():
            st = stage_of.get(nid)
            if st in comp_stage:
                comp_stage[st] += sec
        gt = s.world.ground_truth
        placed = None
        pt = s.world.place_target
        if pt is not None:
            pos, _ = gt.pose(gt.target_name)
            placed = bool(abs(pos[0] - pt["center"][0]) <= pt["size"][0] / 2 + 0.03
                          and abs(pos[1] - pt["center"][1]) <= pt["size"][1] / 2 + 0.03
                          and pos[2] > pt["height"] and gt.tilt(gt.target_name) < 0.35
                          and not any(gt.fingers_touching(gt.target_body)))
        return {"world": world, "pose": pose, "seed": seed, "outcome": result.outcome,
                "lifted": bool(gt.lifted()), "placed": placed, "sim_s": round(result.sim_time, 2),
                "wall_s": round(wall, 1), "sim_stage": {k: round(v, 2) for k, v in sim_stage.items()},
                "compute_stage": {k: round(v, 2) for k, v in comp_stage.items()},
                "failures": [f"{f['node'].split('/')[-1]}: {f['reason'][:140]}" for f in result.failures],
                "base_table_contacts": gt.base_table_contacts(),
                "target_final": [round(float(v), 3) for v in gt.pose(gt.target_name)[0]]}
    finally:
        s.close()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("tree")
    ap.add_argument("--world", nargs="+", default=["scenario1"])
    ap.add_argument("--pose", nargs="+", type=int, default=[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--max-sim-time", type=float, default=400.0)
    ap.add_argument("--viz", default="none", choices=("none", "changes", "live"))
    ap.add_argument("--json", help="append the results to this JSON-lines file")
    args = ap.parse_args(argv)
    ok = True
    for world in args.world:
        for pose in args.pose:
            row = run_one(args.tree, world, pose, args.seed, args.max_sim_time, args.viz)
            ok &= row["outcome"] == "SUCCESS"
            print(json.dumps(row), flush=True)
            if args.json:
                with open(args.json, "a") as fh:
                    fh.write(json.dumps(row) + "\n")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
