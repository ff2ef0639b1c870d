"""Stage attribution and the ground-truth judgement of a trial.

Both read what the skills declare in the catalogue (``Skill.stage``), never node IDs: a tree that
has a node of stage ``grasp`` is judged by the thesis' grasp criterion, one with a node of stage
``place`` also by whether the target came to rest in the place region.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from capermoma_bt.experiments.observer import TrialObserver
from capermoma_bt.experiments.results import STAGES, StageTime, TickRecord, stage_times_from_ticks


def stage_of_skills(built) -> dict[str, str]:
    """Node ID -> stage, as each skill declares it (``Skill.stage``, the catalogue's ``stage``)."""
    out: dict[str, str] = {}
    for info in built.nodes:
        spec = built.catalog.get(info.node_id) if built.catalog is not None else None
        stage = (spec.stage if spec is not None else None) or getattr(
            getattr(info.behaviour, "skill", None), "stage", None
        )
        if stage in STAGES:
            out[info.node_id] = stage
    return out


def stage_times(built, result, tick_dt: float) -> dict[str, StageTime]:
    """Each stage's sim and compute time from what was running in each tick."""
    ticks = result.running_by_tick
    records: list[TickRecord] = []
    for i, (_tick, sim_time, paths) in enumerate(ticks):
        nxt = ticks[i + 1][1] if i + 1 < len(ticks) else sim_time + (tick_dt if result.outcome == "TIMEOUT" else 0.0)
        running = tuple(built.info(built.node(p)).node_id for p in paths)
        records.append(TickRecord(sim_dt=max(nxt - sim_time, 0.0), running=running))
    records.append(TickRecord(sim_dt=0.0, compute_s=dict(result.compute_time_by_skill)))
    return stage_times_from_ticks(records, stage_of_skills(built))


def _target_in_region(session) -> bool:
    """Ground truth: the target rests inside the place region, on its surface, not in the hand."""
    place = session.world.place_target
    if not place:
        return False
    gt = session.world.ground_truth
    pos, _ = gt.pose(gt.target_name)
    center = np.asarray(place["center"], float)[:2]
    yaw = float(place.get("yaw", 0.0))
    c, s = math.cos(-yaw), math.sin(-yaw)
    d = pos[:2] - center
    local = np.array([c * d[0] - s * d[1], s * d[0] + c * d[1]])
    half = np.asarray(place["size"], float)[:2] / 2.0
    held = any(gt.fingers_touching(gt.target_body))
    return bool(np.all(np.abs(local) <= half + 0.02) and pos[2] >= float(place["height"]) - 0.02 and not held)


def _mapped_object(session, context) -> tuple[str | None, float | None]:
    """Which object the target map is of (the nearest object to the map's centre) and how far off."""
    model = context.services.get("world_model")
    if model is None:
        return None, None
    pts, _ = model.mapper.target_cloud()
    if len(pts) == 0:
        return None, None
    centre = pts.mean(axis=0)
    gt = session.world.ground_truth
    best, best_d = None, math.inf
    for name in session.world.built.objects:
        pos, _ = gt.start_poses[name]  # where the objects stood while they were being mapped
        d = float(np.linalg.norm(pos - centre))
        if d < best_d:
            best, best_d = name, d
    return best, best_d


def judge(built, result, observer: TrialObserver, context) -> tuple[str, str, dict[str, Any]]:
    """(outcome, failure reason, metrics) from the run and the ground truth."""
    session = observer.session
    gt = session.world.ground_truth
    stages = set(stage_of_skills(built).values())
    metrics: dict[str, Any] = {
        "tree_outcome": result.outcome,
        "ticks": result.ticks,
        "sim_time_s": round(result.sim_time, 3),
    }
    grasps = "grasp" in stages  # the tree grasps: a skill of its declares the grasp stage
    places = "place" in stages
    if grasps:
        metrics["grasped"] = observer.lifted_ever
    if observer.lifted_at is not None:
        metrics["lifted_at_s"] = round(observer.lifted_at, 3)
    if places:
        metrics["placed"] = _target_in_region(session)
    mapped, offset = _mapped_object(session, context)
    if mapped is not None and offset is not None:  # both or neither
        metrics["mapped_object"] = mapped
        metrics["mapped_offset_m"] = round(offset, 4)
    for key, fn in (("base_contacts", "base_contacts"), ("object_displacement_m", "max_displacement")):
        value = getattr(gt, fn, None)
        if callable(value):
            try:
                metrics[key] = value()
            except Exception:  # noqa: BLE001 - a metric that cannot be read is left out
                pass
    if getattr(result, "wall_guard", None):
        # a wall-clock guard ended the run: the machine's doing, not the seed's, so no outcome of the task
        return "error", result.wall_guard, metrics
    failures = result.failures
    reason = failures[-1]["reason"] if failures else ""
    if result.outcome == "TIMEOUT":
        reason = f"timeout: sim-time budget spent ({reason})" if reason else "timeout: sim-time budget spent"
    if grasps:
        # The thesis' criterion: the robot holds the object, lifted off the table. Placing is our
        # addition and is judged on its own (metrics placed / place_failure), so that the grasp
        # outcomes compare with the thesis'.
        if observer.lifted_ever:
            if places and not metrics["placed"]:
                metrics["place_failure"] = (
                    (reason or "the tree succeeded but the target does not rest in the place region")
                    if result.outcome == "SUCCESS"
                    else (reason or result.outcome.lower())
                )
            return "success", "", metrics
        if result.outcome == "SUCCESS":
            return "failure", "false_success: the tree succeeded but the target was never lifted", metrics
        return "failure", reason or result.outcome.lower(), metrics
    if result.outcome != "SUCCESS":
        return "failure", reason or result.outcome.lower(), metrics
    if mapped is not None and mapped != gt.target_name:
        return "failure", f"wrong_object: the map is of {mapped}, not the target {gt.target_name}", metrics
    return "success", "", metrics
