"""A fake trial function for the campaign tests: no physics, deterministic times from the seed.

It builds tick records like a real trial's tick log and turns them into stage times with the real
:func:`stage_times_from_ticks`, so the results look like real ones. What it does is steered by
``spec.options``:

* ``behaviour``: ``ok`` (default), ``fail`` (a task failure), ``raise`` (ValueError), ``die`` (the
  process kills itself with SIGKILL), ``exit`` (``os._exit(3)``), ``hang`` (sleeps an hour).
* ``sleep_s``: wall seconds to sleep before returning (a slow trial).
* ``fixed_by``: a path; the trial raises (a transient error) until that file exists.
* ``marker_dir``: writes ``start-<trial_id>-<pid>-<nonce>`` on entry and ``done-...`` before returning,
  so tests can count invocations across processes.
"""

from __future__ import annotations

import os
import signal
import time
import uuid
from pathlib import Path

import numpy as np

from capermoma_bt.errors import UserError
from capermoma_bt.experiments.results import TickRecord, TrialResult, TrialSpec, stage_times_from_ticks
from capermoma_bt.robot.sensing import parse_sensing

FAKE_WORLDS = ("scenario1", "scenario2", "scenario3", "scenario4")
FAKE_OBJECTS = ("apple", "mustard_bottle", "coffee_cup")
STAGE_OF_SKILL = {
    "Explore": "exploration",
    "Gaze": "mapping",
    "Approach": "mapping",
    "MapObject": "mapping",
    "PlanBase": "placement",
    "Navigate": "navigation",
    "Grasp": "grasp",
}


def validate_spec(spec: TrialSpec) -> None:
    """The fake worlds: scenario1-4 with 5 poses each, the thesis' objects; any tree name."""
    if spec.world not in FAKE_WORLDS:
        raise UserError(f"unknown world {spec.world!r}", where=f"trial {spec.trial_id}")
    if not 0 <= spec.pose < 5:
        raise UserError(f"pose {spec.pose} out of range 0-4", where=f"trial {spec.trial_id}")
    if spec.object_label not in (None, *FAKE_OBJECTS):
        raise UserError(f"unknown object {spec.object_label!r}", where=f"trial {spec.trial_id}")


def fake_ticks(spec: TrialSpec) -> list[TickRecord]:
    """A plausible tick log: exploration grows with the scenario, no gaze makes mapping slower."""
    rng = np.random.default_rng(spec.seed)
    scenario = FAKE_WORLDS.index(spec.world) if spec.world in FAKE_WORLDS else 0
    dt = 0.1
    ticks: list[TickRecord] = []

    def phase(seconds: float, running: tuple[str, ...], compute: dict[str, float]) -> None:
        for _ in range(max(1, int(round(seconds / dt)))):
            ticks.append(TickRecord(dt, running, compute))

    phase(2 + 15 * scenario * rng.uniform(0.5, 1.5), ("Explore",), {"Explore": 0.002})
    mapping = 8 * rng.uniform(0.7, 1.3) * (5.0 if spec.variant == "no_gaze" else 1.0)
    gaze = ("Gaze",) if spec.variant != "no_gaze" else ()
    phase(mapping, ("Approach", "MapObject", *gaze), {"MapObject": 0.01, **({"Gaze": 0.001} if gaze else {})})
    phase(0.1, ("PlanBase",), {"PlanBase": 1.5 * rng.uniform(0.8, 1.2)})
    phase(6 * rng.uniform(0.5, 1.5), ("Navigate", *gaze), {"Navigate": 0.001})
    phase(12 * rng.uniform(0.9, 1.1), ("Grasp",), {"Grasp": 0.004})
    return ticks


def run_trial_spec(spec: TrialSpec, artefact_dir: Path) -> TrialResult:
    marker_dir = spec.options.get("marker_dir")
    nonce = f"{spec.trial_id}-{os.getpid()}-{uuid.uuid4().hex[:8]}"
    if marker_dir:
        Path(marker_dir, f"start-{nonce}").touch()
    behaviour = spec.options.get("behaviour", "ok")
    fixed_by = spec.options.get("fixed_by")
    if fixed_by and not Path(fixed_by).exists():
        raise RuntimeError(f"{fixed_by} is missing")
    if behaviour == "raise":
        raise ValueError(f"bad grasp pose in {spec.trial_id}")
    if behaviour == "die":
        os.kill(os.getpid(), signal.SIGKILL)
    if behaviour == "exit":
        os._exit(3)
    if behaviour == "hang":
        time.sleep(3600)
    time.sleep(float(spec.options.get("sleep_s", 0.0)))
    stages = stage_times_from_ticks(fake_ticks(spec), STAGE_OF_SKILL)
    rng = np.random.default_rng(spec.seed + 1)
    success = behaviour != "fail" and (spec.variant != "no_reachability" or spec.pose == 2)
    reason = "" if success else ("base hit the table" if spec.variant == "no_reachability" else "grasp slipped")
    total = sum(t.total_s for t in stages.values())
    (artefact_dir / "tick_log.jsonl").write_text("{}\n")
    result = TrialResult(
        spec=spec,
        outcome="success" if success else "failure",
        failure_reason=reason,
        stages=stages,
        metrics={
            "oracle_lower_bound_s": round(total * rng.uniform(0.6, 0.8), 3),
            "base_contacts": int(not success),
            "nonce": nonce,
            "sensing": parse_sensing(spec.options.get("sensing")).canonical(),  # as run_trial records it
        },
        artefacts={"tick_log": f"artefacts/{spec.trial_id}/tick_log.jsonl"},
    )
    if marker_dir:
        Path(marker_dir, f"done-{nonce}").touch()
    return result
