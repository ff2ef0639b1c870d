"""Compute times of the planning algorithms: plan_path, solve_head, solve_ik, plan_joint_path.

Run: ``.venv/bin/python scripts/bench_planning.py [--repeats N]``. Prints a table of wall
times (median, 90th percentile, max) and success counts. Wall time is compute only; the robot's
motion time is accounted for elsewhere (sim time).
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
from scipy import ndimage

from capermoma_bt.planning.arm_motion import plan_joint_path
from capermoma_bt.planning.head import pixel_error, solve_head
from capermoma_bt.planning.ik import solve_ik
from capermoma_bt.planning.kinematics import HsrKinematics
from capermoma_bt.planning.navigation import plan_path_result
from capermoma_bt.robot import hsrb_model
from capermoma_bt.robot.interface import Pose2D


def _room_grid(rng: np.random.Generator, size_m: float = 20.0, res: float = 0.05) -> np.ndarray:
    """A 20 x 20 m grid: outer walls, two inner walls with doors, 25 random tables; inflated 0.4 m."""
    n = int(round(size_m / res))
    occ = np.zeros((n, n), dtype=bool)
    occ[:3, :] = occ[-3:, :] = occ[:, :3] = occ[:, -3:] = True
    occ[:, n // 3 - 2 : n // 3 + 2] = True
    occ[int(0.7 * n) : int(0.7 * n) + 24, n // 3 - 2 : n // 3 + 2] = False  # door 1.2 m
    occ[n // 2 - 2 : n // 2 + 2, n // 3 :] = True
    occ[n // 2 - 2 : n // 2 + 2, int(0.8 * n) : int(0.8 * n) + 24] = False  # door
    for _ in range(25):
        w, h = rng.integers(8, 30, size=2)
        x, y = rng.integers(5, n - 35, size=2)
        occ[y : y + h, x : x + w] = True
    r = int(round((hsrb_model.NAV_ROBOT_RADIUS + hsrb_model.NAV_INFLATION) / res))
    yy, xx = np.mgrid[-r : r + 1, -r : r + 1]
    return ndimage.binary_dilation(occ, structure=(xx**2 + yy**2) <= r**2)


def _free_point(rng: np.random.Generator, blocked: np.ndarray, res: float) -> tuple[float, float]:
    while True:
        iy, ix = rng.integers(0, blocked.shape[0]), rng.integers(0, blocked.shape[1])
        if not blocked[iy, ix]:
            return ((ix + 0.5) * res, (iy + 0.5) * res)


def _row(name: str, times: list[float], ok: int, total: int, note: str = "") -> str:
    t = np.array(times) * 1000.0
    return (
        f"| {name:<28} | {np.median(t):9.2f} | {np.percentile(t, 90):9.2f} | {t.max():9.2f} | "
        f"{ok:>4}/{total:<4} | {note}"
    )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=50, help="queries per algorithm")
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    kin = HsrKinematics()
    rows = []

    # ---- plan_path on a 20 x 20 m grid (400 x 400 cells)
    res = 0.05
    blocked = _room_grid(rng, res=res)
    times, ok, lengths = [], 0, []
    for i in range(args.repeats):
        start, goal = _free_point(rng, blocked, res), _free_point(rng, blocked, res)
        t0 = time.perf_counter()
        result = plan_path_result(blocked, res, (0.0, 0.0), start, goal, time_limit=0.5, seed=i)
        times.append(time.perf_counter() - t0)
        if result.ok:
            ok += 1
            lengths.append(result.path.length())
        elif result.failure.value != "no_path":
            raise AssertionError(result.failure)
    rows.append(
        _row(
            "plan_path 20x20 m, 0.05 m",
            times,
            ok,
            args.repeats,
            f"median length {np.median(lengths):.1f} m (unreachable pairs count as fails)",
        )
    )

    # ---- solve_head
    times, ok = [], 0
    for _ in range(args.repeats * 10):
        base = Pose2D(*rng.uniform(-3, 3, 2), rng.uniform(-math.pi, math.pi))
        lift = float(rng.uniform(0, 0.69))
        b, d, h = rng.uniform(-2.5, 1.5), rng.uniform(0.8, 4.0), rng.uniform(0.0, 1.3)
        target = (base.matrix() @ np.array([d * math.cos(b), d * math.sin(b), h, 1.0]))[:3]
        t0 = time.perf_counter()
        pan, tilt = solve_head(target, base, lift, kin=kin)
        times.append(time.perf_counter() - t0)
        du, dv = pixel_error(target, base, lift, pan, tilt, kin=kin)
        ok += max(abs(du), abs(dv)) < 1.0
    rows.append(_row("solve_head", times, ok, args.repeats * 10, "success: within 1 px"))

    # ---- solve_ik, whole body and arm only
    q0 = {"arm_lift_joint": 0.1, "arm_flex_joint": -0.3, "wrist_flex_joint": -1.2}
    for use_base in (True, False):
        times, ok, iters = [], 0, []
        for i in range(args.repeats * 4):
            q = {n: float(rng.uniform(*hsrb_model.joint_limits(n))) for n in hsrb_model.ARM_JOINTS}
            if use_base:
                q.update(
                    odom_x_joint=rng.uniform(-0.5, 0.5),
                    odom_y_joint=rng.uniform(-0.5, 0.5),
                    odom_t_joint=rng.uniform(-1, 1),
                )
            target = kin.fk(q, "hand_palm_link")
            t0 = time.perf_counter()
            r = solve_ik(kin, target, q0=q0, use_base=use_base, seed=i)
            times.append(time.perf_counter() - t0)
            ok += r.success
            iters.append(r.iterations)
        rows.append(
            _row(
                f"solve_ik {'whole body' if use_base else 'arm only'}",
                times,
                ok,
                args.repeats * 4,
                f"median {np.median(iters):.0f} iterations",
            )
        )

    # ---- plan_joint_path around a box (synthetic validity: palm, wrist, arm-roll origins)
    lo, hi = np.array([0.5, -0.2, 0.5]), np.array([0.8, 0.3, 0.62])
    frames = ("hand_palm_link", "wrist_roll_link", "arm_roll_link")
    checks = [0]

    def is_valid(q) -> bool:
        checks[0] += 1
        return not any(bool(np.all(p[:3, 3] > lo) and np.all(p[:3, 3] < hi)) for p in kin.fk_frames(q, frames).values())

    start = {"arm_lift_joint": 0.05, "arm_flex_joint": -1.57, "wrist_flex_joint": 0.0}
    goal = {"arm_lift_joint": 0.45, "arm_flex_joint": -1.57, "wrist_flex_joint": 0.0}
    times, ok = [], 0
    for i in range(max(args.repeats // 2, 1)):
        checks[0] = 0
        t0 = time.perf_counter()
        path = plan_joint_path(kin, start, goal, list(hsrb_model.ARM_JOINTS), is_valid, seed=i)
        times.append(time.perf_counter() - t0)
        ok += path is not None
    rows.append(
        _row(
            "plan_joint_path 5-DOF, box",
            times,
            ok,
            max(args.repeats // 2, 1),
            f"~{checks[0]} validity checks in the last run",
        )
    )

    print("| algorithm                    | median ms |    p90 ms |    max ms |  ok/total | note")
    print("|------------------------------|-----------|-----------|-----------|-----------|-----")
    for row in rows:
        print(row)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
