#!/usr/bin/env python3
"""Real-time factor of the simulator at the tree's tick rate: physics + camera + laser.

Each tick (10 Hz sim) advances physics by 0.1 s (24 steps of 1/240 s) with the base driving
and the head panning, then renders one camera frame and one laser scan. The real-time factor is
sim seconds / CPU seconds of this process (one core: PyBullet DIRECT is single-threaded and the
laser uses one thread). Run with ``nice``:  nice .venv/bin/python scripts/bench_sim.py [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time

from capermoma_bt.sim.session import open_session


def bench(world: str, size: tuple[int, int], sim_seconds: float, tick: float = 0.1) -> dict:
    with open_session(world, pose=0, seed=0, camera_size=size) as sim:
        robot = sim.robot
        robot.command_joints({"head_tilt_joint": -0.4})
        parts = {"physics": 0.0, "camera": 0.0, "laser": 0.0}
        t_start = time.process_time()
        ticks = int(round(sim_seconds / tick))
        for k in range(ticks):
            # keep the robot busy: drive in a slow circle and sweep the head
            robot.set_base_velocity(0.1, 0.0, 0.2)
            if k % 20 == 0:
                robot.command_joints({"head_pan_joint": 0.8 * math.sin(k / 20.0)})
            t0 = time.process_time()
            sim.step(tick)
            t1 = time.process_time()
            robot.camera_frame()
            t2 = time.process_time()
            robot.laser_scan()
            t3 = time.process_time()
            parts["physics"] += t1 - t0
            parts["camera"] += t2 - t1
            parts["laser"] += t3 - t2
        cpu = time.process_time() - t_start
    per_tick = {k: v / ticks * 1000.0 for k, v in parts.items()}
    return {
        "world": world,
        "width": size[0],
        "height": size[1],
        "sim_s": sim_seconds,
        "cpu_s": cpu,
        "rtf": sim_seconds / cpu,
        "ms_per_tick": per_tick,
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--world", default="scenario2")
    ap.add_argument("--seconds", type=float, default=20.0, help="sim seconds per resolution")
    ap.add_argument("--json", action="store_true", help="print JSON instead of a table")
    args = ap.parse_args(argv)
    rows = [bench(args.world, size, args.seconds) for size in ((640, 480), (320, 240))]
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    print(f"world {args.world}, tick 10 Hz (camera + laser every tick), physics 240 Hz, {args.seconds:g} sim s each")
    print(
        f"{'camera':>9} | {'RTF (sim s / CPU s)':>20} | {'physics ms/tick':>15} | {'camera ms/tick':>14} | "
        f"{'laser ms/tick':>13}"
    )
    for r in rows:
        m = r["ms_per_tick"]
        print(
            f"{r['width']:>4}x{r['height']:<4} | {r['rtf']:>20.1f} | {m['physics']:>15.2f} | {m['camera']:>14.2f} | "
            f"{m['laser']:>13.2f}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
