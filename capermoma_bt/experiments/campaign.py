"""Campaigns of trials: the thesis' experiments as lists of specs, and a runner that survives crashes.

Campaigns (:func:`build_campaign`):

* ``exp1``: scenarios 1-4 x target poses 0-4, tree ``capermoma.xml``, object ``apple`` (20 trials).
* ``exp2``: scenario 2 x poses 0-4, variants ``no_gaze`` (``capermoma_no_gaze.xml``) and
  ``no_reachability`` (``capermoma_no_reachability.xml``), plus the ``full`` tree as the reference
  unless exp1's results already hold it (same seeds, see :func:`trial_seed`).
* ``exp3``: scenario 2, pose index 2 (the thesis' "pose 3": the thesis counts poses from 1, we count
  from 0 everywhere), objects ``mustard_bottle`` and ``coffee_cup``.
* ``random``: N seeded random layouts: a random scenario, pose and seed each, with
  ``options["randomize_layout"] = True`` so that the trial function also jitters the world.
* ``generated``: N procedurally generated worlds (world seeds ``seed .. seed + N - 1``), the full tree
  with placing; see :mod:`capermoma_bt.experiments.generated` (seed ranges, world features).
* ``faults``: exp1's scenarios (pose 0), fault-free and under each fault alone, on the same seeds;
  see :mod:`capermoma_bt.faults.campaign` (``options["faults"]`` picks the faults).

``trials`` repeats every configuration of exp1-3 that many times (``-r0``, ``-r1``... in the ids, each
with its own seed); for ``random`` it is the number of layouts.

The runner (:func:`run_campaign`) runs each trial in a fresh process (``spawn``: a fresh PyBullet
client, no state shared between trials) or as a Ray task, writes each finished trial at once and
atomically to ``OUT/trials/<trial_id>.json``, and on ``resume`` skips every trial whose file exists. A
worker that raises, dies or runs past its wall-clock budget is recorded as an ``error`` with its
reason, and the campaign goes on.
"""

from __future__ import annotations

import contextlib
import ctypes
import fcntl
import importlib
import json
import math
import multiprocessing
import multiprocessing.connection
import os
import shutil
import signal
import sys
import time
import traceback
import zlib
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from capermoma_bt.errors import UserError
from capermoma_bt.experiments.results import (
    TrialResult,
    TrialSpec,
    load_result,
    save_result,
    write_atomic,
    write_csv,
)

#: The trial function of real runs (written next to this module).
DEFAULT_TRIAL_FN = "capermoma_bt.experiments.trial:run_trial_spec"

CAMPAIGNS: tuple[str, ...] = ("exp1", "exp2", "exp3", "random", "perceive", "perceive_gaze", "utility", "generated",
                               "faults")
SCENARIOS: tuple[str, ...] = ("scenario1", "scenario2", "scenario3", "scenario4")
#: Target poses per scenario world (thesis Fig. 5.2); indices 0..4.
POSES_PER_SCENARIO = 5
#: Objects the thesis used as targets.
KNOWN_OBJECTS: tuple[str, ...] = ("apple", "mustard_bottle", "coffee_cup")
#: The tree each variant runs, by file name (resolved by a ``resolve_tree`` function).
VARIANT_TREES: dict[str, str] = {
    "full": "capermoma.xml",
    "no_gaze": "capermoma_no_gaze.xml",
    "no_reachability": "capermoma_no_reachability.xml",
    "perceive": "perceive.xml",
    "perceive_no_gaze": "perceive_no_gaze.xml",
    "utility": "capermoma_utility.xml",
}
#: The thesis' Experiment 3 pose, counted from 0 (its "pose 3").
EXP3_POSE = 2
#: Layouts of the ``random`` campaign when ``trials`` is not given.
DEFAULT_RANDOM_TRIALS = 10

_PROJECT_ROOT = Path(__file__).resolve().parents[2]

#: A trial function: runs one trial, writes its files under the given directory, returns the result.
TrialFn = Callable[[TrialSpec, Path], TrialResult]
ValidateSpec = Callable[[TrialSpec], None]


# ---------------------------------------------------------------------------------------------
# names -> files
# ---------------------------------------------------------------------------------------------

def _search_dirs(sub: str) -> list[Path]:
    return [Path.cwd() / sub, _PROJECT_ROOT / sub]


def default_resolve_tree(name: str) -> str:
    """The path of a tree given by name (``capermoma.xml`` or ``capermoma``) or by path.

    Looks in ``./trees`` and the project's ``trees/``, trying the name as given and with ``.xml``,
    ``.yaml``, ``.yml``. An unknown name is returned as ``trees/<name>`` so that spec validation
    reports it with the rest, before any trial starts.
    """
    if Path(name).is_file():
        return str(Path(name))
    for folder in _search_dirs("trees"):
        for candidate in (name, f"{name}.xml", f"{name}.yaml", f"{name}.yml"):
            path = folder / candidate
            if path.is_file():
                return str(path)
    return str(Path("trees") / name)


def default_resolve_world(name: str) -> Path | None:
    """The world file for a name (``scenario2`` -> ``sim_worlds/scenario2.yaml``) or path; None if missing."""
    if Path(name).is_file():
        return Path(name)
    for folder in _search_dirs("sim_worlds"):
        for candidate in (name, f"{name}.yaml", f"{name}.yml"):
            if (folder / candidate).is_file():
                return folder / candidate
    return None


def default_validate_spec(spec: TrialSpec) -> None:
    """Check a spec before any trial runs: the tree and world files exist, the pose and object are known.

    This default knows the thesis' worlds only by convention (5 poses, the thesis' objects). The
    trial function's module may define its own ``validate_spec(spec)`` (it knows the world files'
    real poses and objects); :func:`run_campaign` then uses that one instead.

    Raises:
        UserError: one line naming the trial and what is wrong.
    """
    where = f"trial {spec.trial_id}"
    if not Path(spec.tree).is_file():
        raise UserError(f"tree file {spec.tree} not found; give a tree name from trees/ or a path", where=where)
    if default_resolve_world(spec.world) is None:
        raise UserError(f"unknown world {spec.world!r}; give a name from sim_worlds/ ({', '.join(SCENARIOS)}) "
                        "or a path to a world file", where=where)
    if not 0 <= spec.pose < POSES_PER_SCENARIO:
        raise UserError(f"pose {spec.pose} out of range; poses count from 0 to {POSES_PER_SCENARIO - 1}",
                        where=where)
    if spec.object_label is not None and spec.object_label not in KNOWN_OBJECTS:
        raise UserError(f"unknown object {spec.object_label!r}; known: {', '.join(KNOWN_OBJECTS)}", where=where)


# ---------------------------------------------------------------------------------------------
# campaign definitions
# ---------------------------------------------------------------------------------------------

def trial_seed(base_seed: int, key: str) -> int:
    """A trial's seed from the campaign's seed and the trial's configuration key.

    Stable across processes and Python versions (CRC-32, not ``hash()``). The key leaves the variant
    and campaign out, so the ablations run on the same seeds as the full system they are compared
    with, and exp2's reference is the very trial exp1 ran.
    """
    state = np.random.SeedSequence([int(base_seed) & 0xFFFFFFFF, zlib.crc32(key.encode())]).generate_state(1)
    return int(state[0] & 0x7FFFFFFF)


def _spec(campaign: str, variant: str, world: str, pose: int, obj: str, rep: int, base_seed: int,
          resolve_tree: Callable[[str], str], options: dict[str, Any]) -> TrialSpec:
    key = f"{world}-pose{pose}-{obj}-r{rep}"
    return TrialSpec(campaign=campaign, trial_id=f"{world}-pose{pose}-{obj}-{variant}-r{rep}",
                     tree=resolve_tree(VARIANT_TREES[variant]), world=world, pose=pose, object_label=obj,
                     seed=trial_seed(base_seed, key), variant=variant, options=dict(options))


def build_campaign(
    name: str,
    *,
    trials: int | None = None,
    seed: int = 0,
    resolve_tree: Callable[[str], str] | None = None,
    include_reference: bool = True,
    options: dict[str, Any] | None = None,
    worlds_dir: Path | None = None,
) -> list[TrialSpec]:
    """The specs of a named campaign.

    Args:
        name: ``exp1``, ``exp2``, ``exp3``, ``random`` or ``perceive`` (the perception half of the
            pipeline, trees/perceive.xml, on exp1's 20 combinations) or ``perceive_gaze`` (that half
            with and without gaze on scenario 2: thesis Experiment 2(a) without the grasp) or
            ``utility`` (exp1 with trees/capermoma_utility.xml: utility-based arbitration).
        trials: repetitions of each configuration (exp1-3, default 1) or the number of layouts
            (``random``, default :data:`DEFAULT_RANDOM_TRIALS`).
        seed: the campaign's seed; every trial's seed derives from it (:func:`trial_seed`).
        resolve_tree: tree name -> path (default :func:`default_resolve_tree`); tests pass fakes.
        include_reference: exp2 only: add the ``full`` variant on scenario 2 (leave it out when
            exp1's results already hold those trials, see :func:`reference_in`).
        options: extra options for every spec (budgets, camera resolution...).
        worlds_dir: ``generated`` only: where the generated world files are written.

    Raises:
        UserError: an unknown campaign or a bad count.
    """
    resolve = resolve_tree or default_resolve_tree
    opts = dict(options or {})
    if trials is not None and trials < 1:
        raise UserError(f"--trials must be at least 1, not {trials}")
    reps = range(trials or 1)
    if name == "exp1":
        return [_spec("exp1", "full", world, pose, "apple", rep, seed, resolve, opts)
                for world in SCENARIOS for pose in range(POSES_PER_SCENARIO) for rep in reps]
    if name == "perceive":
        # issue 4: the perception half alone (explore, gaze, approach, map) on exp1's 20 combinations
        return [_spec("perceive", "perceive", world, pose, "apple", rep, seed, resolve, opts)
                for world in SCENARIOS for pose in range(POSES_PER_SCENARIO) for rep in reps]
    if name == "utility":
        # exp1's 20 trials (same seeds) with utility-based arbitration between exploring and approaching
        return [_spec("utility", "utility", world, pose, "apple", rep, seed, resolve, opts)
                for world in SCENARIOS for pose in range(POSES_PER_SCENARIO) for rep in reps]
    if name == "perceive_gaze":
        # issue 4 item 8: thesis Experiment 2(a) on the perception half alone, with and without gaze
        return [_spec("perceive_gaze", variant, "scenario2", pose, "apple", rep, seed, resolve, opts)
                for variant in ("perceive", "perceive_no_gaze") for pose in range(POSES_PER_SCENARIO)
                for rep in reps]
    if name == "exp2":
        variants = ["no_gaze", "no_reachability"] + (["full"] if include_reference else [])
        return [_spec("exp2", variant, "scenario2", pose, "apple", rep, seed, resolve, opts)
                for variant in variants for pose in range(POSES_PER_SCENARIO) for rep in reps]
    if name == "exp3":
        return [_spec("exp3", "full", "scenario2", EXP3_POSE, obj, rep, seed, resolve, opts)
                for obj in ("mustard_bottle", "coffee_cup") for rep in reps]
    if name == "random":
        rng = np.random.default_rng(seed)
        specs = []
        # Drawn one layout after another, so the first N layouts of a longer campaign are the same.
        for index in range(trials or DEFAULT_RANDOM_TRIALS):
            world = SCENARIOS[int(rng.integers(len(SCENARIOS)))]
            pose = int(rng.integers(POSES_PER_SCENARIO))
            layout_seed = int(rng.integers(0, 2**31 - 1))
            specs.append(TrialSpec(
                campaign="random", trial_id=f"layout{index:03d}-{world}-pose{pose}", tree=resolve(VARIANT_TREES["full"]),
                world=world, pose=pose, object_label="apple", seed=layout_seed, variant="full",
                options={**opts, "randomize_layout": True}))
        return specs
    if name == "faults":
        # exp1's scenarios, one pose each, fault-free and under each fault alone (capermoma_bt.faults.campaign)
        from dataclasses import replace  # noqa: PLC0415

        from capermoma_bt.faults.campaign import fault_specs  # noqa: PLC0415

        def make(world: str, pose: int, rep: int, fault: str, spec_options: dict[str, Any]) -> TrialSpec:
            spec = _spec("faults", "full", world, pose, "apple", rep, seed, resolve, spec_options)
            return replace(spec, trial_id=f"{world}-pose{pose}-apple-{fault}-r{rep}")

        return fault_specs(make, scenarios=SCENARIOS, trials=trials or 1, options=opts)
    if name == "generated":
        from capermoma_bt.experiments.generated import generated_specs  # noqa: PLC0415

        return generated_specs(trials=trials, seed=seed, tree=resolve(VARIANT_TREES["full"]), options=opts,
                               worlds_dir=worlds_dir, trial_seed=trial_seed)
    raise UserError(f"unknown campaign {name!r}; choose one of {', '.join(CAMPAIGNS)}")


def reference_in(results_dir: Path, reference_specs: Sequence[TrialSpec]) -> bool:
    """Whether a campaign directory (exp1's) already holds results for all ``reference_specs``.

    A stored result counts when its world, pose, object, variant and seed match the reference spec.
    """
    stored = {}
    for result in iter_results(Path(results_dir) / "trials"):
        s = result.spec
        stored[(s.scenario, s.pose, s.object_label, s.variant, s.seed)] = result
    return all((s.scenario, s.pose, s.object_label, s.variant, s.seed) in stored for s in reference_specs)


# ---------------------------------------------------------------------------------------------
# running one trial (inside a worker)
# ---------------------------------------------------------------------------------------------

def load_trial_fn(ref: str) -> TrialFn:
    """Import a trial function given as ``"package.module:function"``.

    Raises:
        UserError: the reference is malformed, the module cannot be imported or has no such function.
    """
    module_name, sep, attr = ref.partition(":")
    if not sep or not module_name or not attr:
        raise UserError(f"trial function {ref!r} must be written 'package.module:function'")
    try:
        module = importlib.import_module(module_name)
    except ImportError as err:
        raise UserError(f"cannot import the trial function's module {module_name!r}: {err}") from None
    fn = getattr(module, attr, None)
    if not callable(fn):
        raise UserError(f"module {module_name!r} has no function {attr!r}")
    return fn


def _crash_reason(err: BaseException) -> str:
    first_line = (str(err).strip().splitlines() or [""])[0]
    reason = f"crash: {type(err).__name__}: {first_line}" if first_line else f"crash: {type(err).__name__}"
    return reason[:300]


def trial_module_hook(trial_fn_ref: str, name: str) -> Callable[..., Any] | None:
    """A function the trial function's module may define beside it (``validate_spec``, ``run_command``)."""
    try:
        module = importlib.import_module(trial_fn_ref.partition(":")[0])
    except ImportError:
        return None
    hook = getattr(module, name, None)
    return hook if callable(hook) else None


def run_command_of(spec: TrialSpec, trial_fn_ref: str) -> str:
    """The command line that reproduces ``spec``'s trial, from the trial module's ``run_command(spec)``;
    empty when it has none (or cannot say)."""
    hook = trial_module_hook(trial_fn_ref, "run_command")
    if hook is None:
        return ""
    try:
        return str(hook(spec))
    except Exception:  # noqa: BLE001 - a missing line must never lose a result
        return ""


def execute_trial(spec: TrialSpec, trial_fn_ref: str, artefact_dir: Path) -> TrialResult:
    """Run one trial in this process; an exception becomes an ``error`` result, never escapes.

    The wall-clock time is measured here, around the trial function, and set on the result, and
    so is the trial's ``run_command`` when the trial function's module can write one.
    """
    start = time.perf_counter()
    try:
        fn = load_trial_fn(trial_fn_ref)
        artefact_dir.mkdir(parents=True, exist_ok=True)
        result = fn(spec, artefact_dir)
        if not isinstance(result, TrialResult):
            raise TypeError(f"trial function {trial_fn_ref} returned {type(result).__name__}, not TrialResult")
        if result.spec != spec:
            raise ValueError(f"trial function {trial_fn_ref} returned the result of another spec")
    except Exception as err:  # noqa: BLE001 - a crashing trial is a result, the campaign goes on
        result = TrialResult(spec=spec, outcome="error", failure_reason=_crash_reason(err),
                             traceback=traceback.format_exc())
    result.wall_s = time.perf_counter() - start
    if not result.run_command:
        result.run_command = run_command_of(spec, trial_fn_ref)
    return result


def _die_with_parent(parent_pid: int) -> None:
    """Ask Linux to kill this worker when the campaign process dies (even by SIGKILL).

    Otherwise an orphaned worker would finish its trial after a kill, and a resumed campaign would
    run the same trial a second time beside it.
    """
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError):
            libc = ctypes.CDLL(None, use_errno=True)
            pr_set_pdeathsig = 1
            libc.prctl(pr_set_pdeathsig, signal.SIGKILL, 0, 0, 0)
    if os.getppid() != parent_pid:  # the parent died before prctl took effect
        os._exit(0)


def _local_worker(spec_data: dict[str, Any], trial_fn_ref: str, out_dir: str, parent_pid: int) -> None:
    """Entry point of a local worker process: run one trial, write its result file, exit."""
    _die_with_parent(parent_pid)
    spec = TrialSpec.from_dict(spec_data)
    out = Path(out_dir)
    result = execute_trial(spec, trial_fn_ref, artefact_dir_of(out, spec))
    save_result(result, result_path(out, spec))


#: Environment variables a worker takes from the campaign process (a spawned process inherits them;
#: a Ray worker gets them with its task): they decide which plugins, hence which skills, a trial uses.
WORKER_ENV = ("CAPERMOMA_PLUGINS", "CAPERMOMA_CACHE")


def worker_environment() -> dict[str, Any]:
    """What a remote worker needs to run a trial as a local one would: the campaign's ``sys.path``
    (trial functions of tests and users' modules are found the same way) and :data:`WORKER_ENV`."""
    return {"sys_path": [p for p in sys.path if p], "env": {k: os.environ.get(k) for k in WORKER_ENV}}


def _adopt_environment(environment: dict[str, Any]) -> None:
    for entry in reversed(environment.get("sys_path", [])):
        if entry not in sys.path and Path(entry).exists():
            sys.path.insert(0, entry)
    for key, value in environment.get("env", {}).items():
        if value is None:
            os.environ.pop(key, None)
        else:
            os.environ[key] = value


def _ray_trial(spec_data: dict[str, Any], trial_fn_ref: str, out_dir: str,
               environment: dict[str, Any] | None = None) -> dict[str, Any]:
    """Body of a Ray task: run one trial, return its result as a dict (the driver writes the file)."""
    _adopt_environment(environment or {})
    spec = TrialSpec.from_dict(spec_data)
    return execute_trial(spec, trial_fn_ref, artefact_dir_of(Path(out_dir), spec)).to_dict()


# ---------------------------------------------------------------------------------------------
# the campaign runner
# ---------------------------------------------------------------------------------------------

def result_path(out_dir: Path, spec: TrialSpec) -> Path:
    """Where a trial's result is written: ``OUT/trials/<trial_id>.json``."""
    return Path(out_dir) / "trials" / f"{spec.trial_id}.json"


def artefact_dir_of(out_dir: Path, spec: TrialSpec) -> Path:
    """Where a trial's own files go (tick log, map picture): ``OUT/artefacts/<trial_id>/``."""
    return Path(out_dir) / "artefacts" / spec.trial_id


def iter_results(trials_dir: Path) -> Iterator[TrialResult]:
    """Every result file in a ``trials/`` directory, in name order (temporary files skipped)."""
    trials_dir = Path(trials_dir)
    if not trials_dir.is_dir():
        return
    for path in sorted(trials_dir.glob("*.json")):
        if not path.name.startswith("."):
            yield load_result(path)


@dataclass
class CampaignSummary:
    """What a campaign run gave.

    Attributes:
        out_dir: the campaign directory.
        results: the results of all the run's specs, in spec order (resumed ones included).
        ran: trials run this time.
        skipped: trials found finished and not run again (``resume``).
        wall_s: wall-clock seconds of this run.
    """

    out_dir: Path
    results: list[TrialResult] = field(default_factory=list)
    ran: int = 0
    skipped: int = 0
    wall_s: float = 0.0

    @property
    def successes(self) -> int:
        return sum(r.outcome == "success" for r in self.results)

    @property
    def failures(self) -> int:
        return sum(r.outcome == "failure" for r in self.results)

    @property
    def errors(self) -> int:
        return sum(r.outcome == "error" for r in self.results)

    @property
    def csv_path(self) -> Path:
        return self.out_dir / "results.csv"

    def line(self) -> str:
        """One line for people."""
        return (f"{len(self.results)} trials ({self.ran} run, {self.skipped} resumed): {self.successes} succeeded, "
                f"{self.failures} failed, {self.errors} errors; {self.wall_s:.1f} s wall; results in {self.out_dir}")


def validate_specs(specs: Sequence[TrialSpec], validate_spec: ValidateSpec) -> None:
    """Check all specs before any trial starts; raise one UserError naming the first problem and the count."""
    problems: list[str] = []
    seen: set[str] = set()
    for spec in specs:
        if spec.trial_id in seen:
            problems.append(f"trial id {spec.trial_id!r} appears twice; trial ids must be unique")
        seen.add(spec.trial_id)
        try:
            validate_spec(spec)
        except UserError as err:
            problems.append(str(err))
    if problems:
        more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
        raise UserError(problems[0] + more)


def _same_trial(a: TrialSpec, b: TrialSpec) -> bool:
    def key(s: TrialSpec) -> tuple:
        return (s.trial_id, s.scenario, Path(s.tree).name, s.pose, s.object_label, s.seed, s.variant,
                json.dumps(s.options, sort_keys=True))
    return key(a) == key(b)


@contextlib.contextmanager
def _campaign_lock(out_dir: Path) -> Iterator[None]:
    """Hold ``OUT/.lock`` so that two runners never work in one directory (released even on SIGKILL)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    handle = open(out_dir / ".lock", "w")  # noqa: SIM115 - held for the whole campaign
    try:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise UserError("another campaign is running in this directory; wait for it or choose another --out",
                            where=str(out_dir)) from None
        yield
    finally:
        handle.close()


def _resolve_validator(trial_fn_ref: str, validate_spec: ValidateSpec | None) -> ValidateSpec:
    if validate_spec is not None:
        return validate_spec
    return trial_module_hook(trial_fn_ref, "validate_spec") or default_validate_spec


class _Progress:
    """A rich progress bar with ETA on stderr, or nothing."""

    def __init__(self, enabled: bool, total: int, done: int, label: str) -> None:
        self._bar = None
        self.counts = {"success": 0, "failure": 0, "error": 0}
        if not enabled:
            return
        from rich.console import Console
        from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn,
                                   TimeRemainingColumn)
        self._bar = Progress(
            TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
            TextColumn("[green]{task.fields[ok]} ok[/] [red]{task.fields[fail]} failed[/] "
                       "[yellow]{task.fields[err]} errors[/]"),
            TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(),
            console=Console(stderr=True), transient=False)
        self._bar.start()
        self._task = self._bar.add_task(label, total=total, completed=done, ok=0, fail=0, err=0)

    def advance(self, result: TrialResult) -> None:
        self.counts[result.outcome] += 1
        if self._bar is not None:
            self._bar.update(self._task, advance=1, ok=self.counts["success"], fail=self.counts["failure"],
                             err=self.counts["error"])

    def close(self) -> None:
        if self._bar is not None:
            self._bar.stop()


def _import_ray() -> Any:
    try:
        import ray  # noqa: PLC0415 - optional dependency, imported only for --backend ray
    except ImportError:
        raise UserError("the Ray backend needs ray: pip install 'capermoma-bt[ray]'") from None
    return ray


# ---------------------------------------------------------------------------------------------
# executors: where trials run. One campaign loop (:func:`run_trials`) drives any of them.
# ---------------------------------------------------------------------------------------------

@dataclass
class Finished:
    """What an executor reports for a trial that is no longer running.

    Attributes:
        result: the trial's result, or None when its worker died without one.
        reason: why there is no result (``crash: worker process died (SIGKILL)``).
        written: the worker wrote the result file itself (the loop then does not write it again).
    """

    result: TrialResult | None
    reason: str = ""
    written: bool = False


class Executor:
    """Runs one trial per fresh worker process, somewhere. The campaign loop uses only these methods.

    Handles are whatever the executor likes (a process, a Ray object reference), hashable.
    """

    #: Shown in messages.
    name = "executor"

    def open(self) -> None:
        """Get ready (start or join a cluster); raise UserError when that cannot be done."""

    def start(self, spec: TrialSpec) -> Any:
        """Start ``spec``'s trial in a fresh worker; return its handle."""
        raise NotImplementedError

    def wait(self, handles: Sequence[Any], timeout: float) -> list[Any]:
        """The handles among ``handles`` whose trial has ended, waiting at most ``timeout`` seconds."""
        raise NotImplementedError

    def collect(self, handle: Any) -> Finished:
        """The end of an ended trial (its result, or why there is none)."""
        raise NotImplementedError

    def cancel(self, handle: Any) -> None:
        """Kill a running trial's worker (wall budget exceeded, campaign interrupted)."""
        raise NotImplementedError

    def close(self) -> None:
        """Release what :meth:`open` took."""


class LocalExecutor(Executor):
    """One fresh ``spawn`` process per trial on this machine; each writes its own result file, so
    that a result finished just before the campaign is killed is never lost."""

    name = "local"

    def __init__(self, trial_fn: str, out: Path) -> None:
        self.trial_fn, self.out = trial_fn, out
        self._context = multiprocessing.get_context("spawn")

    def start(self, spec: TrialSpec) -> Any:
        process = self._context.Process(target=_local_worker, name=f"trial-{spec.trial_id}",
                                        args=(spec.to_dict(), self.trial_fn, str(self.out), os.getpid()),
                                        daemon=False)
        process.start()
        process.spec = spec  # type: ignore[attr-defined]
        return process

    def wait(self, handles: Sequence[Any], timeout: float) -> list[Any]:
        multiprocessing.connection.wait([h.sentinel for h in handles], timeout=timeout)
        return [h for h in handles if not h.is_alive()]

    def collect(self, handle: Any) -> Finished:
        handle.join()
        path = result_path(self.out, handle.spec)
        if path.exists():
            return Finished(load_result(path), written=True)
        return Finished(None, _exit_reason(handle.exitcode))

    def cancel(self, handle: Any) -> None:
        handle.kill()
        handle.join()


class RayExecutor(Executor):
    """One Ray task per trial, each in a fresh worker process (``max_calls=1``), on a local Ray or a
    cluster (``address``). Ray does not retry a task itself (``max_retries=0``): the campaign loop
    retries a trial whose worker died, the same way for every executor. The driver writes results."""

    name = "ray"

    def __init__(self, trial_fn: str, out: Path, address: str | None = None, num_cpus: int | None = None) -> None:
        self.trial_fn, self.out, self.address, self.num_cpus = trial_fn, out, address, num_cpus
        self.ray = _import_ray()
        self._started = False
        self._remote = None
        self._environment = worker_environment()

    def open(self) -> None:
        ray = self.ray
        if not ray.is_initialized():
            kwargs: dict[str, Any] = {"address": self.address, "ignore_reinit_error": True, "log_to_driver": False}
            if self.address is None and self.num_cpus is not None:
                kwargs["num_cpus"] = self.num_cpus
            try:
                ray.init(**kwargs)
            except Exception as err:  # noqa: BLE001 - whatever Ray says, one line for people
                where = self.address or "a local Ray"
                raise UserError(f"cannot start or join Ray at {where}: {type(err).__name__}: "
                                f"{(str(err).splitlines() or [''])[0]}") from None
            self._started = True
        self._remote = ray.remote(num_cpus=1, max_calls=1, max_retries=0)(_ray_trial)

    def start(self, spec: TrialSpec) -> Any:
        return self._remote.remote(spec.to_dict(), self.trial_fn, str(self.out), self._environment)

    def wait(self, handles: Sequence[Any], timeout: float) -> list[Any]:
        ready, _ = self.ray.wait(list(handles), num_returns=1, timeout=timeout)
        return list(ready)

    def collect(self, handle: Any) -> Finished:
        try:
            return Finished(TrialResult.from_dict(self.ray.get(handle)))
        except self.ray.exceptions.RayError as err:  # the task never returned: its worker or node died
            return Finished(None, f"crash: worker process died ({type(err).__name__})")

    def cancel(self, handle: Any) -> None:
        with contextlib.suppress(Exception):
            self.ray.cancel(handle, force=True)

    def close(self) -> None:
        if self._started:
            self.ray.shutdown()


def make_executor(backend: str, trial_fn: str, out: Path, *, ray_address: str | None = None,
                  workers: int | None = None) -> Executor:
    """The executor of a backend name (``local`` or ``ray``)."""
    if backend == "local":
        return LocalExecutor(trial_fn, out)
    if backend == "ray":
        return RayExecutor(trial_fn, out, address=ray_address)
    raise UserError(f"unknown backend {backend!r}; choose local or ray")


#: How often a trial whose worker died (killed, out of memory, a lost node) is started again
#: before it is recorded as an ``error``. A trial function that raises is not retried: that is
#: its result (an ``error`` that ``--resume`` runs again).
MAX_ATTEMPTS = 3


def run_trials(executor: Executor, todo: Sequence[TrialSpec], trial_fn: str, out: Path, workers: int,
               wall_budget_s: float | None, bar: _Progress, max_attempts: int = MAX_ATTEMPTS
               ) -> dict[str, TrialResult]:
    """The campaign loop: at most ``workers`` trials at once on ``executor``; every result written at once.

    A trial whose worker died without a result runs again (up to ``max_attempts`` in all) in a
    fresh worker; one past ``wall_budget_s`` is killed and recorded as an ``error``
    (``timeout: ...``), not retried.
    """
    pending: deque[tuple[TrialSpec, int]] = deque((spec, 1) for spec in todo)
    running: dict[Any, tuple[TrialSpec, float, int]] = {}
    finished: dict[str, TrialResult] = {}

    def record(spec: TrialSpec, result: TrialResult, written: bool) -> None:
        if not result.run_command:
            result.run_command = run_command_of(spec, trial_fn)
            written = False
        if not written:
            save_result(result, result_path(out, spec))
        finished[spec.trial_id] = result
        bar.advance(result)

    try:
        while pending or running:
            while pending and len(running) < workers:
                spec, attempt = pending.popleft()
                # leftovers of an earlier attempt (a killed worker, an error being retried) go first
                shutil.rmtree(artefact_dir_of(out, spec), ignore_errors=True)
                result_path(out, spec).unlink(missing_ok=True)
                running[executor.start(spec)] = (spec, time.perf_counter(), attempt)
            ended = executor.wait(list(running), timeout=0.25)
            now = time.perf_counter()
            for handle in ended:
                spec, began, attempt = running.pop(handle)
                end = executor.collect(handle)
                if end.result is not None:
                    record(spec, end.result, end.written)
                elif attempt < max_attempts:
                    pending.appendleft((spec, attempt + 1))  # a fresh worker, at once
                else:
                    record(spec, _error_result(spec, f"{end.reason} (attempt {attempt} of {max_attempts})",
                                               now - began), False)
            for handle, (spec, began, _attempt) in list(running.items()):
                if wall_budget_s is not None and now - began > wall_budget_s:
                    executor.cancel(handle)
                    del running[handle]
                    record(spec, _error_result(spec, f"timeout: wall-clock budget of {wall_budget_s:g} s exceeded",
                                               now - began), False)
    finally:
        for handle in running:  # interrupted: leave no worker behind
            executor.cancel(handle)
    return finished


def run_campaign(
    specs: Sequence[TrialSpec],
    trial_fn: str,
    out_dir: Path | str,
    workers: int = 2,
    backend: str = "local",
    resume: bool = False,
    progress: bool = True,
    *,
    validate_spec: ValidateSpec | None = None,
    wall_budget_s: float | None = None,
    ray_address: str | None = None,
    retry_errors: bool = True,
    executor: Executor | None = None,
    max_attempts: int = MAX_ATTEMPTS,
) -> CampaignSummary:
    """Run trials in parallel; write each result at once and atomically; survive crashes and kills.

    Args:
        specs: the trials, with unique ids.
        trial_fn: ``"package.module:function"``, a function ``fn(spec, artefact_dir) -> TrialResult``
            importable by the workers. It must enforce the sim-time budget itself (a trial past it
            is a ``failure`` with reason ``"timeout: ..."``). Its module may define
            ``validate_spec(spec)`` and ``run_command(spec)`` (the command line that reproduces a
            trial, recorded in each result).
        out_dir: the campaign directory; results go to ``trials/<trial_id>.json``, the trial's own
            files to ``artefacts/<trial_id>/``, all results to ``results.csv``, the specs to
            ``campaign.json``.
        workers: trials at once (processes, or Ray tasks in flight).
        backend: ``local`` (one fresh ``spawn`` process per trial) or ``ray`` (one Ray task per trial
            with ``max_calls=1``, so again a fresh worker process per trial).
        resume: skip trials whose result file exists (after checking it belongs to the same spec).
            Without it, a directory that already holds results is refused.
        progress: show a progress bar with ETA on stderr.
        validate_spec: checks one spec, raising UserError; default: the trial module's own
            ``validate_spec`` if it has one, else :func:`default_validate_spec`. All specs are checked
            before any trial starts (and before the directory is touched).
        wall_budget_s: wall-clock seconds a trial may take before it is killed and recorded as an
            ``error`` with reason ``"timeout: ..."``; None for no limit.
        ray_address: the Ray cluster's address (None starts or joins a local Ray).
        retry_errors: with ``resume``, run the trials whose stored outcome is ``error`` again (an
            error is no result of the trial: a crash, a dead worker, a wall-clock limit); False
            keeps them as they are.
        executor: where the trials run (default: :func:`make_executor` of ``backend``); tests pass
            their own, e.g. a :class:`RayExecutor` on a small local Ray.
        max_attempts: starts of a trial whose worker dies without a result, before it is an error.

    Returns:
        The campaign's summary, with the results of all ``specs`` in their order.

    Raises:
        UserError: bad specs, an unknown backend, a trial function that cannot be imported, ray
            missing, a directory with results but no ``resume``, or results of other specs in it.
    """
    start = time.perf_counter()
    out = Path(out_dir)
    if backend not in ("local", "ray"):
        raise UserError(f"unknown backend {backend!r}; choose local or ray")
    if workers < 1:
        raise UserError(f"--workers must be at least 1, not {workers}")
    if wall_budget_s is not None and not (wall_budget_s > 0 and math.isfinite(wall_budget_s)):
        raise UserError(f"the wall budget must be a positive number of seconds, not {wall_budget_s}")
    if not specs:
        raise UserError("the campaign has no trials")
    load_trial_fn(trial_fn)  # fail here, in one line, rather than in every worker
    validate_specs(specs, _resolve_validator(trial_fn, validate_spec))
    if executor is None:
        executor = make_executor(backend, trial_fn, out, ray_address=ray_address)

    with _campaign_lock(out):
        trials_dir = out / "trials"
        trials_dir.mkdir(parents=True, exist_ok=True)
        for stale in trials_dir.glob(".*.tmp"):  # a write cut off by a kill; its trial runs again
            stale.unlink()
        done: dict[str, TrialResult] = {}
        for spec in specs:
            path = result_path(out, spec)
            if path.exists():
                if not resume:
                    raise UserError("already holds trial results; pass --resume to continue that campaign, "
                                    "or choose another --out", where=str(out))
                stored = load_result(path)
                if not _same_trial(stored.spec, spec):
                    raise UserError(f"holds a result of trial {spec.trial_id} made with other settings "
                                    "(seed, pose, object, tree or options); choose another --out", where=str(path))
                if stored.outcome == "error" and retry_errors:
                    continue  # an error is no result: it runs again
                done[spec.trial_id] = stored
        todo = [spec for spec in specs if spec.trial_id not in done]
        manifest = {"campaign": sorted({s.campaign for s in specs}), "trial_fn": trial_fn,
                    "specs": [s.to_dict() for s in specs]}
        write_atomic(out / "campaign.json", json.dumps(manifest, indent=2) + "\n")

        label = ", ".join(sorted({s.campaign for s in specs}))
        finished: dict[str, TrialResult] = {}
        if todo:
            executor.open()
            bar = _Progress(progress, total=len(specs), done=len(done), label=label)
            try:
                finished = run_trials(executor, todo, trial_fn, out, workers, wall_budget_s, bar, max_attempts)
            finally:
                bar.close()
                executor.close()
        done.update(finished)
        summary = CampaignSummary(out_dir=out, results=[done[s.trial_id] for s in specs], ran=len(finished),
                                  skipped=len(specs) - len(todo))
        write_csv(summary.results, summary.csv_path)
    summary.wall_s = time.perf_counter() - start
    return summary


def _error_result(spec: TrialSpec, reason: str, wall_s: float) -> TrialResult:
    return TrialResult(spec=spec, outcome="error", failure_reason=reason, wall_s=wall_s)


def _exit_reason(exitcode: int | None) -> str:
    if exitcode is not None and exitcode < 0:
        try:
            name = signal.Signals(-exitcode).name
        except ValueError:
            name = f"signal {-exitcode}"
        return f"crash: worker process died ({name})"
    return f"crash: worker process exited with code {exitcode} without a result"
