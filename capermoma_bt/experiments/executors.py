"""Where trials run: one fresh worker process per trial, on this machine or on Ray.

The campaign loop (:func:`capermoma_bt.experiments.campaign.run_trials`) drives any
:class:`Executor`; :class:`LocalExecutor` spawns processes, :class:`RayExecutor` starts Ray tasks.
Inside a worker, :func:`execute_trial` runs the trial function and turns any exception into an
``error`` result.
"""

from __future__ import annotations

import contextlib
import ctypes
import importlib
import multiprocessing
import multiprocessing.connection
import os
import signal
import sys
import time
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from capermoma_bt.errors import UserError
from capermoma_bt.experiments.results import TrialResult, TrialSpec, load_result, save_result

#: The trial function of real runs (written next to this module).
DEFAULT_TRIAL_FN = "capermoma_bt.experiments.trial:run_trial_spec"

#: A trial function: runs one trial, writes its files under the given directory, returns the result.
TrialFn = Callable[[TrialSpec, Path], TrialResult]


def result_path(out_dir: Path, spec: TrialSpec) -> Path:
    """Where a trial's result is written: ``OUT/trials/<trial_id>.json``."""
    return Path(out_dir) / "trials" / f"{spec.trial_id}.json"


def artefact_dir_of(out_dir: Path, spec: TrialSpec) -> Path:
    """Where a trial's own files go (tick log, map picture): ``OUT/artefacts/<trial_id>/``."""
    return Path(out_dir) / "artefacts" / spec.trial_id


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
        result = TrialResult(
            spec=spec, outcome="error", failure_reason=_crash_reason(err), traceback=traceback.format_exc()
        )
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


def _ray_trial(
    spec_data: dict[str, Any], trial_fn_ref: str, out_dir: str, environment: dict[str, Any] | None = None
) -> dict[str, Any]:
    """Body of a Ray task: run one trial, return its result as a dict (the driver writes the file)."""
    _adopt_environment(environment or {})
    spec = TrialSpec.from_dict(spec_data)
    return execute_trial(spec, trial_fn_ref, artefact_dir_of(Path(out_dir), spec)).to_dict()


def _import_ray() -> Any:
    try:
        import ray  # noqa: PLC0415 - optional dependency, imported only for --backend ray
    except ImportError:
        raise UserError("the Ray backend needs ray: pip install 'capermoma-bt[ray]'") from None
    return ray


# ---------------------------------------------------------------------------------------------
# executors: where trials run. One campaign loop (:func:`~capermoma_bt.experiments.campaign.run_trials`)
# drives any of them.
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
        process = self._context.Process(
            target=_local_worker,
            name=f"trial-{spec.trial_id}",
            args=(spec.to_dict(), self.trial_fn, str(self.out), os.getpid()),
            daemon=False,
        )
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
        self._remote: Any = None  # the Ray remote function, made in open()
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
                raise UserError(
                    f"cannot start or join Ray at {where}: {type(err).__name__}: {(str(err).splitlines() or [''])[0]}"
                ) from None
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


def make_executor(
    backend: str, trial_fn: str, out: Path, *, ray_address: str | None = None, workers: int | None = None
) -> Executor:
    """The executor of a backend name (``local`` or ``ray``)."""
    if backend == "local":
        return LocalExecutor(trial_fn, out)
    if backend == "ray":
        return RayExecutor(trial_fn, out, address=ray_address)
    raise UserError(f"unknown backend {backend!r}; choose local or ray")


def _exit_reason(exitcode: int | None) -> str:
    if exitcode is not None and exitcode < 0:
        try:
            name = signal.Signals(-exitcode).name
        except ValueError:
            name = f"signal {-exitcode}"
        return f"crash: worker process died ({name})"
    return f"crash: worker process exited with code {exitcode} without a result"
