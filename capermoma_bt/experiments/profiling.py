"""Where a trial's wall time goes: a per-component profile of trials, with the real-time factor.

``capermoma bench speed`` runs a fixed set of trials (exp1's pose-0 trial of every scenario, on
exp1's seeds, one at a time, headless) under a :class:`Profiler` and writes ``speed.json`` and
``speed.md``; ``capermoma report --results-md`` puts the table into docs/results.md when a results
root holds them (:func:`profile_lines`).

The profiler times named components by wrapping the functions and methods that do their work
(:data:`COMPONENTS`): the head camera's render, the laser, the physics step, the detector, the
TSDF integration, the planners, the tree tick, the tick log. The wrapper only reads the wall
clock around the call and passes arguments and results through, so a profiled trial moves exactly
as an unprofiled one (its ``trajectory_sha256`` is the same; the tests check it). Times are
exclusive: a planner called from a skill counts as the planner, not as the skill, so the
components add up to the trial's wall time, and what no component claims is the trial's setup
(world loading, building the tree, the oracle bound's own code, judging, the map picture).
"""

from __future__ import annotations

import functools
import importlib
import json
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

#: Where ``bench speed`` writes, under its ``--out`` root (no ``trials/`` folder: the report's
#: campaigns never count these trials twice).
SPEED_DIR = "speed"
SPEED_JSON = "speed.json"
SPEED_MD = "speed.md"
#: The component that holds what no other claims (the trial function's own code).
SETUP = "setup"


@dataclass(frozen=True)
class Component:
    """One row of the profile: a name, what it is, and the callables whose time it counts.

    Attributes:
        name: short name (the JSON key).
        label: what it is, for the table.
        targets: ``"module:Qualified.name"`` of functions or methods; a module-level function is
            wrapped in every module that imported it by name.
    """

    name: str
    label: str
    targets: tuple[str, ...]


#: The components, outermost first. Each call is timed once, for the innermost component running.
COMPONENTS: tuple[Component, ...] = (
    Component(
        SETUP,
        "trial setup and judging (world, tree build, oracle bound, map picture)",
        ("capermoma_bt.experiments.trial:run_spec",),
    ),
    Component(
        "runner",
        "runner loop (tick records, blackboard writes, bookkeeping)",
        ("capermoma_bt.framework.runner:run_built",),
    ),
    Component("tree", "tree tick: control nodes, decorators, blackboard", ("py_trees.trees:BehaviourTree.tick",)),
    Component("skills", "skills' own code (start, step, stop)", ("capermoma_bt.framework.skill:SkillNode._call",)),
    Component("tick_log", "tick-log writing (JSON lines)", ("capermoma_bt.framework.ticklog:TickLogWriter.write",)),
    Component(
        "observer",
        "ground truth sampling and trajectory digest",
        ("capermoma_bt.experiments.observer:TrialObserver.step",),
    ),
    Component("physics", "physics step (PyBullet)", ("capermoma_bt.sim.session:SimSession.step",)),
    Component(
        "controllers",
        "robot controllers (base, joints, gripper)",
        (
            "capermoma_bt.sim.robot:SimRobot.control_step",
            "capermoma_bt.sim.robot:SimRobot.after_physics_step",
        ),
    ),
    Component(
        "render",
        "head camera render (RGB-D)",
        ("capermoma_bt.sim.rendering:HeadCamera.frame", "capermoma_bt.sim.rendering:HeadCamera.skip"),
    ),
    Component("laser", "base laser scan", ("capermoma_bt.sim.rendering:BaseLaser.scan",)),
    Component(
        "detector",
        "object detector",
        (
            "capermoma_bt.perception.oracle:OracleDetector.detect",
            "capermoma_bt.perception.color:ColorDetector.detect",
            "capermoma_bt.perception.learned:LearnedDetector.detect",
        ),
    ),
    Component(
        "world_model",
        "world model update (occupancy, tracking)",
        ("capermoma_bt.perception.world_model:WorldModel.update",),
    ),
    Component(
        "tsdf",
        "TSDF integration and clouds",
        (
            "capermoma_bt.mapping.tsdf:TargetMapper.integrate",
            "capermoma_bt.mapping.tsdf:TargetMapper.integrate_scene",
            "capermoma_bt.mapping.tsdf:TargetMapper.target_cloud",
            "capermoma_bt.mapping.tsdf:TargetMapper.scene_cloud",
            "capermoma_bt.mapping.tsdf:TargetMapper.observed_surface",
        ),
    ),
    Component("nbv", "next-best-view search", ("capermoma_bt.mapping.nbv:next_best_view",)),
    Component("grasp_synthesis", "grasp synthesis", ("capermoma_bt.grasping.candidates:synthesize_grasps_detailed",)),
    Component(
        "placement",
        "base placement (reachability map)",
        (
            "capermoma_bt.reachability.placement:place_base",
            "capermoma_bt.reachability.place_spots:region_spots",
            "capermoma_bt.reachability.place_spots:free_spots",
            "capermoma_bt.reachability.place_spots:stop_near",
        ),
    ),
    Component(
        "nav_planner",
        "path planning (base)",
        (
            "capermoma_bt.planning.navigation:plan_path_result",
            "capermoma_bt.planning.navigation:grid_distance",
        ),
    ),
    Component("nav_follow", "path following (base)", ("capermoma_bt.planning.navigator:Navigator.step",)),
    Component(
        "arm_planner",
        "arm motion planning and IK",
        (
            "capermoma_bt.planning.grasp_motion:plan_grasp_motion",
            "capermoma_bt.planning.grasp_motion:plan_place_motion",
            "capermoma_bt.planning.grasp_motion:plan_carry_fold",
            "capermoma_bt.planning.arm_motion:plan_joint_path",
            "capermoma_bt.planning.ik:solve_ik",
        ),
    ),
)


@dataclass
class Profile:
    """Exclusive wall seconds and call counts by component."""

    seconds: dict[str, float] = field(default_factory=dict)
    calls: dict[str, int] = field(default_factory=dict)
    #: targets that could not be found (a module that failed to import, a renamed function)
    missing: list[str] = field(default_factory=list)

    def total(self) -> float:
        return sum(self.seconds.values())


class Profiler:
    """Wraps the components' callables while active (``with Profiler() as prof:``).

    Args:
        components: what to time (default :data:`COMPONENTS`).
        clock: the wall clock (``time.perf_counter``).
    """

    def __init__(
        self, components: Sequence[Component] = COMPONENTS, clock: Callable[[], float] = time.perf_counter
    ) -> None:
        self.components = tuple(components)
        self.clock = clock
        self.profile = Profile()
        self._stack: list[float] = []  # per active timed call: the time its timed callees took
        self._undo: list[Callable[[], None]] = []

    def timed(self, name: str, fn: Callable[..., Any]) -> Callable[..., Any]:
        """``fn`` with its exclusive time counted for component ``name``."""
        profile, stack, clock = self.profile, self._stack, self.clock

        @functools.wraps(fn)
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            stack.append(0.0)
            t0 = clock()
            try:
                return fn(*args, **kwargs)
            finally:
                spent = clock() - t0
                inner = stack.pop()
                profile.seconds[name] = profile.seconds.get(name, 0.0) + spent - inner
                profile.calls[name] = profile.calls.get(name, 0) + 1
                if stack:
                    stack[-1] += spent

        wrapper.__profiled__ = fn  # type: ignore[attr-defined]
        return wrapper

    def __enter__(self) -> Profiler:
        for component in self.components:
            self.profile.seconds.setdefault(component.name, 0.0)
            self.profile.calls.setdefault(component.name, 0)
            for target in component.targets:
                if not self._patch(component.name, target):
                    self.profile.missing.append(target)
        return self

    def __exit__(self, *exc: object) -> None:
        while self._undo:
            self._undo.pop()()

    def _patch(self, name: str, target: str) -> bool:
        module_name, _, qualname = target.partition(":")
        try:
            owner: Any = importlib.import_module(module_name)
        except Exception:  # noqa: BLE001 - an optional component (a detector that does not import)
            return False
        *path, attr = qualname.split(".")
        for part in path:
            owner = getattr(owner, part, None)
            if owner is None:
                return False
        if isinstance(owner, type):
            return self._patch_method(name, owner, attr)
        original = getattr(owner, attr, None)
        if not callable(original):
            return False
        wrapper = self.timed(name, original)
        # the function, wherever it was imported by name (``from x import f`` binds it elsewhere too)
        for module in list(sys.modules.values()):
            namespace = getattr(module, "__dict__", None)
            if not isinstance(namespace, dict):
                continue
            for key, value in list(namespace.items()):
                if value is original:
                    namespace[key] = wrapper
                    self._undo.append(functools.partial(namespace.__setitem__, key, original))
        return True

    def _patch_method(self, name: str, cls: type, attr: str) -> bool:
        raw = cls.__dict__.get(attr)
        if raw is None:
            return False
        if isinstance(raw, (staticmethod, classmethod)):
            replacement: Any = type(raw)(self.timed(name, raw.__func__))
        elif callable(raw):
            replacement = self.timed(name, raw)
        else:
            return False
        setattr(cls, attr, replacement)
        self._undo.append(functools.partial(setattr, cls, attr, raw))
        return True


@contextmanager
def profiled(components: Sequence[Component] = COMPONENTS) -> Iterator[Profile]:
    """``with profiled() as profile:`` the components' times accumulate in ``profile``."""
    with Profiler(components) as profiler:
        yield profiler.profile


def trial_profile(profile: Profile, *, wall_s: float, sim_s: float) -> dict[str, Any]:
    """One trial's profile as JSON-able data: seconds, calls and share per component, the real-time factor."""
    total = profile.total() or 1e-12
    return {
        "wall_s": round(wall_s, 4),
        "sim_s": round(sim_s, 4),
        "real_time_factor": round(sim_s / wall_s, 4) if wall_s > 0 else None,
        "components": {
            name: {
                "s": round(seconds, 4),
                "calls": profile.calls.get(name, 0),
                "share": round(seconds / total, 4),
            }
            for name, seconds in profile.seconds.items()
        },
        "missing": list(profile.missing),
    }


def labels(components: Sequence[Component] = COMPONENTS) -> dict[str, str]:
    return {c.name: c.label for c in components}


def summary(trials: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """The campaign's profile: every trial's, plus the components summed over them."""
    wall = sum(t["profile"]["wall_s"] for t in trials)
    sim = sum(t["profile"]["sim_s"] for t in trials)
    seconds: dict[str, float] = {}
    for t in trials:
        for name, row in t["profile"]["components"].items():
            seconds[name] = seconds.get(name, 0.0) + row["s"]
    total = sum(seconds.values()) or 1e-12
    return {
        "trials": list(trials),
        "wall_s": round(wall, 4),
        "sim_s": round(sim, 4),
        "real_time_factor": round(sim / wall, 4) if wall > 0 else None,
        "components": {name: {"s": round(s, 4), "share": round(s / total, 4)} for name, s in seconds.items()},
        "labels": labels(),
    }


def profile_lines(data: dict[str, Any], *, heading: str = "##") -> list[str]:
    """The Markdown of a ``speed.json``: components by total time, then one line per trial."""
    names = labels()
    names.update(data.get("labels") or {})
    rows = sorted(data["components"].items(), key=lambda item: -item[1]["s"])
    trials = data["trials"]
    lines = [
        f"{heading} Where the wall time goes (`capermoma bench speed`)",
        "",
        f"{len(trials)} trials, one at a time, headless: {data['sim_s']:.1f} s simulated in "
        f"{data['wall_s']:.1f} s wall, real-time factor {data['real_time_factor']:.2f} "
        "(simulated seconds per wall second). Times are exclusive: each second counts once, for the "
        "innermost component running.",
        "",
        "| component | what | wall s | share |",
        "|---|---|---:|---:|",
    ]
    lines += [
        f"| {name} | {names.get(name, name)} | {row['s']:.2f} | {100 * row['share']:.1f} % |"
        for name, row in rows
        if row["s"] > 0
    ]
    lines += [
        "",
        "| trial | outcome | sim s | wall s | real-time factor | trajectory |",
        "|---|---|---:|---:|---:|---|",
    ]
    for t in trials:
        p = t["profile"]
        rtf = p["real_time_factor"]
        lines.append(
            f"| {t['trial_id']} | {t['outcome']} | {p['sim_s']:.1f} | {p['wall_s']:.1f} | "
            f"{rtf:.2f} | `{t['trajectory_sha256'][:12]}` |"
            if rtf is not None
            else f"| {t['trial_id']} | {t['outcome']} | {p['sim_s']:.1f} | {p['wall_s']:.1f} | - | - |"
        )
    return [*lines, ""]


def write_speed(out_dir: Path, trials: Sequence[dict[str, Any]], *, commit: str = "") -> tuple[Path, Path]:
    """Write ``speed.json`` and ``speed.md`` in ``out_dir``; their paths."""
    out_dir.mkdir(parents=True, exist_ok=True)
    data = summary(trials)
    data["commit"] = commit
    json_path, md_path = out_dir / SPEED_JSON, out_dir / SPEED_MD
    json_path.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
    md_path.write_text("\n".join(profile_lines(data, heading="#")), encoding="utf-8")
    return json_path, md_path


def find_speed(results_dir: Path) -> Path | None:
    """The ``speed.json`` of a results root (``ROOT/speed/speed.json``) or of the speed folder itself."""
    for candidate in (results_dir / SPEED_DIR / SPEED_JSON, results_dir / SPEED_JSON):
        if candidate.is_file():
            return candidate
    return None


def load_speed(path: Path) -> dict[str, Any]:
    return dict(json.loads(path.read_text(encoding="utf-8")))


def speed_section(results_dir: Path, *, heading: str = "###") -> str:
    """The profile's Markdown for a report on ``results_dir``, or ``""`` when it holds no ``speed.json``."""
    found = find_speed(results_dir)
    if found is None:
        return ""
    data = load_speed(found)
    lines = profile_lines(data, heading=heading)
    if data.get("commit"):
        lines.insert(2, f"Profiled at commit `{data['commit']}` (`{found}`).")
        lines.insert(3, "")
    return "\n".join(lines)
