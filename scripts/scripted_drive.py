#!/usr/bin/env python3
"""Drive the simulated HSR through a short script (base, head, arm, gripper); headless unless --gui.

.venv/bin/python scripts/scripted_drive.py [--world scenario1] [--gui]
"""

from __future__ import annotations

import argparse
import sys

from capermoma_bt.errors import UserError
from capermoma_bt.sim.scripted_drive import run_scripted_drive
from capermoma_bt.sim.session import open_session


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--world", default="scenario1", help="world file or shipped name")
    ap.add_argument("--gui", action="store_true", help="open the PyBullet window (needs a display)")
    args = ap.parse_args(argv)
    try:
        with open_session(args.world, seed=0, gui=args.gui) as sim:
            for row in run_scripted_drive(sim):
                extra = {k: v for k, v in row.items() if k not in ("step", "sim_s", "ok")}
                print(
                    f"{row['step']:15s} {row['sim_s']:6.2f} sim s  {'ok' if row['ok'] else 'TIMED OUT'}  "
                    f"{extra if extra else ''}"
                )
            b = sim.robot.base_pose()
            print(
                f"end: base at ({b.x:.3f}, {b.y:.3f}, {b.theta:.3f}), sim time {sim.now():.2f} s, "
                f"base contact: {sim.robot.base_in_contact()}"
            )
    except UserError as err:
        print(f"scripted_drive: error: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
