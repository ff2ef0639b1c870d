"""Compare two campaign directories trial by trial: outcome, sim time, time to the lift, trajectory digest.

    .venv/bin/python scripts/compare_trials.py BASELINE_DIR NEW_DIR     # e.g. results/exp1 /tmp/new/exp1

Exit 0 when every trial of NEW_DIR is in BASELINE_DIR with the same ``metrics.trajectory_sha256``,
1 when some differ or are missing, 2 on bad input. Wall times are printed beside, for reading only.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any


def load_trials(campaign_dir: Path) -> dict[str, dict[str, Any]]:
    """``trial_id -> result`` of the ``trials/*.json`` under ``campaign_dir``."""
    out: dict[str, dict[str, Any]] = {}
    for path in sorted((campaign_dir / "trials").glob("*.json")):
        result = json.loads(path.read_text(encoding="utf-8"))
        out[result["spec"]["trial_id"]] = result
    return out


def compare(base: dict[str, dict[str, Any]], new: dict[str, dict[str, Any]]) -> tuple[list[str], int]:
    """One line per trial of ``new`` and the number of trials that differ from (or are missing in) ``base``."""
    lines, differ = [], 0
    for tid in sorted(new):
        rn, rb = new[tid], base.get(tid)
        if rb is None:
            lines.append(f"{tid}: MISSING in the baseline")
            differ += 1
            continue
        mb, mn = rb["metrics"], rn["metrics"]
        same = bool(mn.get("trajectory_sha256")) and mb.get("trajectory_sha256") == mn.get("trajectory_sha256")
        differ += not same
        lines.append(
            f"{tid}: {'same' if same else 'DIFFERENT'} trajectory; outcome {rb['outcome']} -> {rn['outcome']}, "
            f"sim {mb.get('sim_time_s')} -> {mn.get('sim_time_s')} s, lifted at {mb.get('lifted_at_s')} -> "
            f"{mn.get('lifted_at_s')} s, wall {rb.get('wall_s', 0):.1f} -> {rn.get('wall_s', 0):.1f} s"
        )
    lifted = sum(1 for r in new.values() if r["metrics"].get("lifted_at_s") is not None)
    lines.append(f"{len(new) - differ} of {len(new)} trials with the baseline's trajectory; lifted {lifted}/{len(new)}")
    return lines, differ


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("baseline", type=Path, help="campaign directory with trials/*.json (e.g. results/exp1)")
    parser.add_argument("new", type=Path, help="campaign directory to compare with it")
    args = parser.parse_args(argv)
    for path in (args.baseline, args.new):
        if not (path / "trials").is_dir():
            print(
                f"error: {path} holds no trials/ folder; give a campaign directory such as results/exp1",
                file=sys.stderr,
            )
            return 2
    lines, differ = compare(load_trials(args.baseline), load_trials(args.new))
    print("\n".join(lines))
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
