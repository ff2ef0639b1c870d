"""What one trial is and what came out of it: specs, results, stage times, JSON.

A :class:`TrialSpec` names everything that fixes a trial (tree, world, target pose, object, seed,
variant). A :class:`TrialResult` holds its outcome and the time of each stage of the task, split into
simulated seconds (the robot moving, at the real HSR's limits) and compute seconds (the time a real
robot would wait for the algorithms). Both round-trip through JSON with a schema version; results
also become one CSV row each (:mod:`capermoma_bt.experiments.results_csv`).

Stage attribution (:func:`stage_times_from_ticks`) decides which stage a tick's time belongs to from
the leaf skills that were RUNNING in that tick, never from guesses about the tree's structure.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import tempfile
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from capermoma_bt.errors import UserError

#: Version of the JSON layout of a trial result. Bump it when a field changes meaning or goes away.
SCHEMA_VERSION = 1
SCHEMA_NAME = "capermoma_bt.trial_result"

#: The task's stages in pipeline order. ``other`` collects time in which no mapped skill ran (for
#: example ticks where only conditions or unknown third-party skills were active), so that the stages
#: always add up to the total.
STAGES: tuple[str, ...] = ("exploration", "mapping", "placement", "navigation", "grasp", "place", "other")
#: The stages the thesis reports (its CSV and tables have no ``place`` and no ``other``).
THESIS_STAGES: tuple[str, ...] = ("exploration", "mapping", "placement", "navigation", "grasp")
#: Key of the sum of all stages in :attr:`TrialResult.stages`.
TOTAL = "total"

#: When skills of several stages run in the same tick, the tick's simulated time goes to the stage
#: that comes first here: the most advanced stage of the pipeline wins, because a helper running in
#: parallel (gaze beside approach-and-map, mapping beside the navigation to the grasp pose) serves
#: the stage that is under way and must not take its time.
DEFAULT_STAGE_PRIORITY: tuple[str, ...] = ("place", "grasp", "navigation", "placement", "mapping", "exploration")

OUTCOMES = ("success", "failure", "error")


@dataclass(frozen=True)
class StageTime:
    """Time spent in one stage: simulated seconds plus compute seconds."""

    sim_s: float = 0.0
    compute_s: float = 0.0

    @property
    def total_s(self) -> float:
        """The stage's time as the thesis counts it: the robot's motion plus the wait for computing."""
        return self.sim_s + self.compute_s

    def __add__(self, other: StageTime) -> StageTime:
        return StageTime(self.sim_s + other.sim_s, self.compute_s + other.compute_s)

    def to_dict(self) -> dict[str, float]:
        return {"sim_s": self.sim_s, "compute_s": self.compute_s, "total_s": self.total_s}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> StageTime:
        return cls(float(data.get("sim_s", 0.0)), float(data.get("compute_s", 0.0)))


def _refuse_constant(name: str) -> Any:
    """``json.loads`` hook: results hold finite numbers, never ``NaN`` or ``Infinity``."""
    raise ValueError(f"{name} is not a number a trial result holds")


def _check_json_value(value: Any, where: str) -> None:
    try:
        json.dumps(value, allow_nan=False)
    except (TypeError, ValueError) as err:
        raise UserError(f"{where} must hold plain JSON values (str, number, bool, list, dict): {err}") from None


@dataclass(frozen=True)
class TrialSpec:
    """Everything that fixes one trial. Two equal specs give equal results.

    Attributes:
        campaign: the campaign it belongs to (``exp1``, ``exp2``, ``exp3``, ``random`` or a user's name).
        trial_id: a stable identifier, unique within the campaign; also the result's file name.
        tree: path of the tree file to run.
        world: a world name (``scenario2``) or the path of a world file.
        pose: index of the target's pose in the world, counted from 0 (the thesis' "pose 3" is 2).
        object_label: label of the target object; ``None`` keeps the world's own target.
        seed: seed of the trial's random generator (world jitter, sensor noise, sampling).
        variant: which configuration of the system runs (``full``, ``no_gaze``, ``no_reachability``...).
        options: further settings for the trial function (budgets, camera resolution...), plain JSON.
    """

    campaign: str
    trial_id: str
    tree: str
    world: str
    pose: int = 0
    object_label: str | None = None
    seed: int = 0
    variant: str = "full"
    options: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not self.trial_id or any(c in self.trial_id for c in "/\\\0") or self.trial_id.startswith("."):
            raise UserError(f"trial id {self.trial_id!r} cannot be a file name; use letters, digits, '-', '_'")
        _check_json_value(self.options, f"trial {self.trial_id}: options")
        # A private copy, so that nobody changes a frozen spec through the caller's dict.
        object.__setattr__(self, "options", json.loads(json.dumps(self.options)))

    def __hash__(self) -> int:  # the options dict is not hashable; the identity is campaign + id
        return hash((self.campaign, self.trial_id))

    @property
    def scenario(self) -> str:
        """The world's short name: ``scenario2`` for ``sim_worlds/scenario2.yaml``."""
        return Path(self.world).stem if self.world.endswith((".yaml", ".yml")) else self.world

    def to_dict(self) -> dict[str, Any]:
        """Every field by name, in declaration order (``options`` a copy): what :meth:`from_dict` reads."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> TrialSpec:
        return cls(
            campaign=str(data["campaign"]),
            trial_id=str(data["trial_id"]),
            tree=str(data["tree"]),
            world=str(data["world"]),
            pose=int(data["pose"]),
            object_label=None if data.get("object_label") is None else str(data["object_label"]),
            seed=int(data["seed"]),
            variant=str(data.get("variant", "full")),
            options=dict(data.get("options") or {}),
        )


def _zero_stages() -> dict[str, StageTime]:
    return {stage: StageTime() for stage in STAGES}


@dataclass
class TrialResult:
    """What one trial gave.

    Attributes:
        spec: the trial's spec.
        outcome: ``success`` (the robot holds the object lifted off the table, and placed it where the
            tree asks for a place), ``failure`` (the task failed: a skill gave up, the sim-time budget
            ran out...) or ``error`` (the trial could not run to its end: an exception, a worker that
            died, the wall-clock budget).
        failure_reason: one line, empty on success (``"crash: ValueError: ..."``, ``"timeout: ..."``).
        stages: time per stage (keys :data:`STAGES`); missing stages count as zero. ``total`` is
            always their sum (see :attr:`total`).
        wall_s: wall-clock seconds of the whole trial, set-up included, measured by the runner.
        metrics: further numbers (``base_contacts``, ``object_displacement_m``,
            ``oracle_lower_bound_s``...), plain JSON.
        artefacts: paths of the trial's files (``tick_log``, ``map_png``...), relative to the
            campaign directory where possible.
        traceback: the Python traceback of an ``error``, for people who debug.
        run_command: the ``capermoma run`` line that reproduces the trial, tick for tick (empty when
            the trial function has none, e.g. a test's fake trials).
    """

    spec: TrialSpec
    outcome: str
    failure_reason: str = ""
    stages: dict[str, StageTime] = field(default_factory=_zero_stages)
    wall_s: float = 0.0
    metrics: dict[str, Any] = field(default_factory=dict)
    artefacts: dict[str, str] = field(default_factory=dict)
    traceback: str | None = None
    run_command: str = ""

    def __post_init__(self) -> None:
        if self.outcome not in OUTCOMES:
            raise ValueError(f"outcome must be one of {OUTCOMES}, not {self.outcome!r}")
        unknown = set(self.stages) - set(STAGES) - {TOTAL}
        if unknown:
            raise ValueError(f"unknown stage(s) {sorted(unknown)}; stages are {STAGES}")
        stages = _zero_stages()
        stages.update({k: v for k, v in self.stages.items() if k != TOTAL})
        self.stages = stages

    @property
    def succeeded(self) -> bool:
        return self.outcome == "success"

    @property
    def total(self) -> StageTime:
        """The sum of all stages (the thesis' "total execution time" is its ``total_s``)."""
        out = StageTime()
        for stage in STAGES:
            out = out + self.stages[stage]
        return out

    def stage(self, name: str) -> StageTime:
        """The time of a stage, or of ``total``."""
        return self.total if name == TOTAL else self.stages[name]

    def to_dict(self) -> dict[str, Any]:
        stages = {name: t.to_dict() for name, t in self.stages.items()}
        stages[TOTAL] = self.total.to_dict()
        return {
            "schema": SCHEMA_NAME,
            "schema_version": SCHEMA_VERSION,
            "spec": self.spec.to_dict(),
            "outcome": self.outcome,
            "failure_reason": self.failure_reason,
            "stages": stages,
            "wall_s": self.wall_s,
            "metrics": dict(self.metrics),
            "artefacts": dict(self.artefacts),
            "traceback": self.traceback,
            "run_command": self.run_command,
        }

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2, sort_keys=False, allow_nan=False) + "\n"

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *, where: str = "trial result") -> TrialResult:
        if data.get("schema") != SCHEMA_NAME:
            raise UserError(f"not a capermoma trial result (schema {data.get('schema')!r})", where=where)
        version = data.get("schema_version")
        if version != SCHEMA_VERSION:
            raise UserError(
                f"trial result schema version {version!r}, this capermoma reads version "
                f"{SCHEMA_VERSION}; re-run the campaign with this version",
                where=where,
            )
        try:
            stages = {name: StageTime.from_dict(t) for name, t in data.get("stages", {}).items() if name != TOTAL}
            result = cls(
                spec=TrialSpec.from_dict(data["spec"]),
                outcome=str(data["outcome"]),
                failure_reason=str(data.get("failure_reason", "")),
                stages=stages,
                wall_s=float(data.get("wall_s", 0.0)),
                metrics=dict(data.get("metrics") or {}),
                artefacts={str(k): str(v) for k, v in (data.get("artefacts") or {}).items()},
                traceback=data.get("traceback"),
                run_command=str(data.get("run_command") or ""),
            )
        except (KeyError, TypeError, ValueError, AttributeError, OverflowError) as err:
            raise UserError(f"malformed trial result: {type(err).__name__}: {err}", where=where) from None
        except UserError as err:  # a spec that TrialSpec refuses (a trial id that is no file name, ...)
            raise UserError(f"malformed trial result: {err}", where=where) from None
        times = [("wall_s", result.wall_s)] + [
            (f"stages.{n}.{k}", v)
            for n, t in stages.items()
            for k, v in (("sim_s", t.sim_s), ("compute_s", t.compute_s))
        ]
        for name, value in times:
            if not math.isfinite(value) or value < 0.0:
                raise UserError(
                    f"malformed trial result: {name} is {value}, not a time (a finite number >= 0)", where=where
                )
        return result

    @classmethod
    def from_json(cls, text: str, *, where: str = "trial result") -> TrialResult:
        try:
            data = json.loads(text, parse_constant=_refuse_constant)
        except json.JSONDecodeError as err:
            raise UserError(f"{err.lineno}:{err.colno}: not valid JSON: {err.msg}", where=where) from None
        except (ValueError, RecursionError) as err:
            raise UserError(f"not a trial result: {err}", where=where) from None
        if not isinstance(data, dict):
            raise UserError("a trial result must be a JSON object", where=where)
        return cls.from_dict(data, where=where)


# ---------------------------------------------------------------------------------------------
# files
# ---------------------------------------------------------------------------------------------


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` so that readers see the old file or the whole new one, never a part.

    A temporary file in the same directory is written, flushed and fsynced, then renamed over
    ``path`` (``os.replace`` is atomic on POSIX); the directory is fsynced too so that the rename
    survives a power cut. Temporary files start with ``.`` and end with ``.tmp``.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            handle.write(text)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp_name, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp_name)
        raise
    dir_fd = os.open(path.parent, os.O_RDONLY)
    try:
        os.fsync(dir_fd)
    finally:
        os.close(dir_fd)


def save_result(result: TrialResult, path: Path) -> None:
    """Write one result as JSON, atomically."""
    write_atomic(path, result.to_json())


def load_result(path: Path) -> TrialResult:
    """Read one result written by :func:`save_result`."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as err:
        raise UserError(f"cannot read: {err.strerror}", where=str(path)) from None
    except UnicodeDecodeError as err:
        raise UserError(f"byte {err.start} is not UTF-8 text: not a trial result", where=str(path)) from None
    return TrialResult.from_json(text, where=str(path))


# ---------------------------------------------------------------------------------------------
# stage attribution from the tick log
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class TickRecord:
    """What the stage attribution needs from one tick.

    Attributes:
        sim_dt: simulated seconds from this tick to the next one (the time in which the commands
            issued by the running skills are carried out).
        running: class names of the leaf skills whose status after this tick was RUNNING; a class
            may appear more than once (two instances).
        compute_s: wall-clock seconds each skill class spent computing in this tick (summed over its
            instances). Skills that finished in this tick (SUCCESS/FAILURE) appear here too.
    """

    sim_dt: float
    running: tuple[str, ...] = ()
    compute_s: Mapping[str, float] = field(default_factory=dict)

    @classmethod
    def coerce(cls, record: TickRecord | Mapping[str, Any]) -> TickRecord:
        """Accept a :class:`TickRecord` or a mapping with the same keys (a tick-log JSON line)."""
        if isinstance(record, TickRecord):
            return record
        return cls(
            sim_dt=float(record["sim_dt"]),
            running=tuple(record.get("running", ())),
            compute_s=dict(record.get("compute_s", {})),
        )


def stage_times_from_ticks(
    tick_records: Iterable[TickRecord | Mapping[str, Any]],
    stage_of_skill: Mapping[str, str],
    stage_priority: Sequence[str] = DEFAULT_STAGE_PRIORITY,
) -> dict[str, StageTime]:
    """The time of each stage, from which skills were running in each tick.

    The rule, exactly:

    * **Simulated time.** A tick's ``sim_dt`` goes, whole, to one stage: among the stages of the
      skills in ``running`` that ``stage_of_skill`` knows, the one that comes first in
      ``stage_priority`` (by default the most advanced stage of the pipeline: gaze (mapping) beside
      approach (mapping) and explore (exploration) gives mapping; mapping beside the navigation to
      the grasp pose gives navigation). When no running skill has a stage, the tick goes to
      ``other``. Time is never split or counted twice, so the stages add up to the trial's sim time.
    * **Compute time.** Each skill's ``compute_s`` goes to that skill's own stage (``other`` for a
      skill ``stage_of_skill`` does not know), whether or not other skills ran beside it: computing
      happens one skill after another within a tick, so it does add up.

    Args:
        tick_records: one record per tick, in order (:class:`TickRecord` or mappings with keys
            ``sim_dt``, ``running``, ``compute_s``).
        stage_of_skill: skill class name -> stage, a stage from :data:`STAGES`.
        stage_priority: stages from the one that wins to the one that yields; stages missing from
            it rank after all those listed, in :data:`STAGES` order.

    Returns:
        A StageTime for every stage in :data:`STAGES` (zero where nothing ran).

    Raises:
        ValueError: a stage name that is not in :data:`STAGES`, or a negative time.
    """
    bad = {s for s in list(stage_of_skill.values()) + list(stage_priority) if s not in STAGES}
    if bad:
        raise ValueError(f"unknown stage(s) {sorted(bad)}; stages are {STAGES}")
    rank = {stage: i for i, stage in enumerate(stage_priority)}
    for stage in STAGES:
        rank.setdefault(stage, len(rank))
    sim = dict.fromkeys(STAGES, 0.0)
    compute = dict.fromkeys(STAGES, 0.0)
    for raw in tick_records:
        record = TickRecord.coerce(raw)
        if record.sim_dt < 0 or not math.isfinite(record.sim_dt):
            raise ValueError(f"tick sim_dt must be a finite time >= 0, not {record.sim_dt}")
        stages = [stage_of_skill[name] for name in record.running if name in stage_of_skill]
        sim[min(stages, key=rank.__getitem__) if stages else "other"] += record.sim_dt
        for name, seconds in record.compute_s.items():
            if seconds < 0 or not math.isfinite(seconds):
                raise ValueError(f"compute time of {name} must be a finite time >= 0, not {seconds}")
            compute[stage_of_skill.get(name, "other")] += float(seconds)
    return {stage: StageTime(sim[stage], compute[stage]) for stage in STAGES}
