"""Benchmark: compute time of base placement (10 grasps, a 10 m x 10 m grid at 5 cm) and of grasp synthesis.

Run: ``nice .venv/bin/python scripts/bench_placement.py [--repeats 50]``. Prints medians; no
assertions (speed targets are reported, not tested).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from capermoma_bt.grasping import AboveSurface, synthesize_grasps  # noqa: E402
from capermoma_bt.reachability import default_map, place_base  # noqa: E402
from tests.grasping.synthetic_clouds import sphere_cloud, table_cloud  # noqa: E402
from tests.reachability.placement_scene import ORIGIN, RESOLUTION, TABLE_Z, room_grid  # noqa: E402


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=50)
    args = parser.parse_args()
    t0 = time.perf_counter()
    rmap = default_map(show_progress=True)
    print(f"map: {rmap.num_cells} cells, loaded in {time.perf_counter() - t0:.2f} s")
    pts, nrm = sphere_cloud()
    table = table_cloud()
    synth = []
    for seed in range(3):
        t = time.perf_counter()
        grasps = synthesize_grasps(
            pts, nrm, table, rng=np.random.default_rng(seed), approach_constraints=[AboveSurface(TABLE_Z)]
        )
        synth.append(time.perf_counter() - t)
    print(
        f"grasp synthesis (apple, {len(pts)} object + {len(table)} scene points, 200 samples): "
        f"median {statistics.median(synth) * 1e3:.0f} ms over {len(synth)}"
    )
    blocked = room_grid()
    rng = np.random.default_rng(0)
    times, proposals = [], []
    for _ in range(args.repeats):
        robot = (float(rng.uniform(-3.5, -1.0)), float(rng.uniform(-3.0, 3.0)))
        t = time.perf_counter()
        res = place_base(grasps, rmap, blocked, RESOLUTION, ORIGIN, robot, target_xyz=pts.mean(axis=0))
        times.append(time.perf_counter() - t)
        proposals.append(res.stats["proposals"])
    ms = np.array(times) * 1e3
    print(
        f"placement ({len(grasps)} grasps + flipped twins, grid {blocked.shape}, "
        f"~{int(np.median(proposals))} proposals): median {np.median(ms):.1f} ms, p90 {np.percentile(ms, 90):.1f} ms, "
        f"max {ms.max():.1f} ms over {args.repeats}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
