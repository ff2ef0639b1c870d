"""Time the per-tick perception and mapping updates on a synthetic 320 x 240 frame.

Usage: ``.venv/bin/python scripts/bench_perception.py [--repeat N]``. Prints the median and the
90th percentile wall time of each step in milliseconds (compute time only; nothing is simulated).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from capermoma_bt.mapping import OccupancyGrid, TargetMapper, grid_frontiers, next_best_view
from capermoma_bt.perception import ColorDetector, EntropyHeadPolicy, OracleDetector, TargetTracker, detection_point
from capermoma_bt.perception.synthetic import Box, Sphere, SyntheticScene, look_at, render_frame, render_scan
from capermoma_bt.robot.interface import Pose2D


def timed(fn, repeat: int) -> tuple[float, float]:
    fn()  # warm-up
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append((time.perf_counter() - t0) * 1e3)
    return float(np.median(times)), float(np.percentile(times, 90))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=30)
    args = ap.parse_args()
    scene = SyntheticScene(
        spheres=[
            Sphere((2.0, 0.0, 0.80), 0.04, (0.85, 0.1, 0.1), 5, "apple"),
            Sphere((2.0, 0.3, 0.82), 0.05, (0.9, 0.75, 0.1), 6, "mustard_bottle"),
        ],
        boxes=[
            Box((1.7, -0.4, 0.0), (2.3, 0.6, 0.76), (0.5, 0.35, 0.2), 3, "table"),
            Box((-1.0, 1.5, 0.0), (0.0, 2.5, 0.5), (0.3, 0.5, 0.3), 4, "sofa"),
        ],
        room=((-4, -3, 0), (6, 4, 2.5)),
    )
    frame = render_frame(scene, look_at((0.5, 0.0, 1.1), (2.0, 0.0, 0.8)))
    T_laser = np.eye(4)
    T_laser[:3, 3] = (0.5, 0.0, 0.2)
    scan = render_scan(scene, T_laser, n_beams=720)
    grid = OccupancyGrid()
    oracle = OracleDetector(labels=["apple"], false_positive_rate=0.1, rng=np.random.default_rng(0))
    color = ColorDetector(labels=["apple"])
    entropy = EntropyHeadPolicy(dwell_calls=0, reach_tolerance=10.0)
    tracker = TargetTracker("apple")
    det = oracle.detect(frame)[0]
    mapper = TargetMapper()
    rows = [
        ("occupancy.update_scan (720 beams)", lambda: grid.update_scan(scan)),
        ("occupancy.update_depth (320x240)", lambda: grid.update_depth(frame)),
        ("occupancy scan + depth", lambda: (grid.update_scan(scan), grid.update_depth(frame))),
        ("occupancy.plan_blocked", lambda: grid.plan_blocked()),
        ("OracleDetector.detect", lambda: oracle.detect(frame)),
        ("ColorDetector.detect", lambda: color.detect(frame)),
        ("EntropyHeadPolicy.next_target", lambda: entropy.next_target(frame.rgb, 0.0, 0.0)),
        ("detection_point", lambda: detection_point(det, frame)),
        ("TargetTracker.update", lambda: tracker.update(frame, [det])),
        ("TargetMapper.integrate target only", lambda: mapper.integrate(frame, det.mask, scene=False)),
        ("TargetMapper.integrate target + scene", lambda: mapper.integrate(frame, det.mask)),
        ("TargetMapper.target_cloud (fresh)", lambda: (setattr(mapper, "_target_cache", None), mapper.target_cloud())),
        ("frontiers", lambda: grid_frontiers(grid)),
        ("next_best_view", lambda: next_best_view(grid, Pose2D(0.5, 0.0, 0.0), np.random.default_rng(0))),
    ]
    print(f"{'step':42s} {'median ms':>10s} {'p90 ms':>8s}")
    for name, fn in rows:
        med, p90 = timed(fn, args.repeat)
        print(f"{name:42s} {med:10.2f} {p90:8.2f}")


if __name__ == "__main__":
    main()
