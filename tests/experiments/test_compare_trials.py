"""scripts/compare_trials.py: two campaigns compared by their trials' trajectory digests."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "compare_trials.py"


def _campaign(root: Path, digests: dict[str, str]) -> Path:
    (root / "trials").mkdir(parents=True)
    for tid, digest in digests.items():
        result = {
            "spec": {"trial_id": tid},
            "outcome": "success",
            "wall_s": 3.0,
            "metrics": {"trajectory_sha256": digest, "sim_time_s": 12.5, "lifted_at_s": 8.0},
        }
        (root / "trials" / f"{tid}.json").write_text(json.dumps(result), encoding="utf-8")
    return root


def _run(*args: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(SCRIPT), *map(str, args)], capture_output=True, text=True, check=False)


def test_same_digests_pass_and_another_digest_or_a_missing_trial_fails(tmp_path):
    base = _campaign(tmp_path / "base", {"a": "11", "b": "22"})
    same = _campaign(tmp_path / "same", {"a": "11", "b": "22"})
    other = _campaign(tmp_path / "other", {"a": "11", "b": "23", "c": "33"})
    ok = _run(base, same)
    assert ok.returncode == 0 and "2 of 2 trials with the baseline's trajectory" in ok.stdout
    bad = _run(base, other)
    assert bad.returncode == 1
    assert "b: DIFFERENT trajectory" in bad.stdout and "c: MISSING in the baseline" in bad.stdout
    assert "1 of 3 trials" in bad.stdout


def test_a_folder_without_trials_is_one_line_and_exit_2(tmp_path):
    out = _run(tmp_path, tmp_path)
    assert out.returncode == 2 and out.stderr.count("\n") == 1 and "no trials/ folder" in out.stderr
