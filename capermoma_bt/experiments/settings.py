"""The settings of a trial: ONE place for the defaults of ``capermoma run --world`` and ``capermoma bench``.

Light on purpose (no simulator, no plugins): the command line reads its defaults and help texts from
here, and :func:`run_command` writes the ``capermoma run`` line that reproduces a campaign's trial.
"""

from __future__ import annotations

import json
import math
import os
import shlex
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from capermoma_bt.errors import UserError
from capermoma_bt.experiments.results import TrialSpec
from capermoma_bt.faults.spec import canonical, parse_faults
from capermoma_bt.robot.sensing import DEFAULT_SENSING, parse_sensing

#: The project's trees/ folder; a tree given by name (``capermoma``) is looked up there.
TREES_DIR = Path(__file__).resolve().parents[2] / "trees"


def resolve_tree(name_or_path: str | Path) -> Path:
    """A tree file from a path or a name in trees/ (``capermoma`` -> trees/capermoma.xml)."""
    path = Path(name_or_path)
    if path.is_file():
        return path
    for suffix in (".xml", ".yaml", ".yml"):
        candidate = TREES_DIR / f"{name_or_path}{suffix}"
        if candidate.is_file():
            return candidate
    names = sorted({p.stem for p in TREES_DIR.glob("*.xml")})
    raise UserError(f"tree {name_or_path!r} not found; give a path or one of: {', '.join(names)}")


#: The detector plugin a trial uses when none is named (``run --detector``, ``bench --detector``).
DEFAULT_DETECTOR = "oracle"
#: Simulated seconds a trial may use before it fails as a timeout (``run --max-sim-time``, ``bench --sim-budget``).
DEFAULT_MAX_SIM_TIME = 900.0
#: Ticks per simulated second.
DEFAULT_TICK_RATE_HZ = 10.0
#: The head camera's (width, height); the intrinsics scale with it.
DEFAULT_CAMERA_SIZE = (320, 240)
#: The keys of ``TrialSpec.options`` that the trial function reads (anything else is a bad option).
TRIAL_OPTIONS = (
    "detector",
    "detector_params",
    "sim_budget_s",
    "tick_rate_hz",
    "camera_size",
    "randomize_layout",
    "main_tree",
    "external",
    "faults",
    "sensing",
)
#: Keys of ``TrialSpec.options`` that describe a trial without shaping it (the ``generated`` campaign's
#: world seed and world features, which the report reads): accepted, ignored by the trial.
DESCRIPTIVE_OPTIONS = ("world_seed", "world_features")


@dataclass(frozen=True)
class TrialSettings:
    """Everything besides the spec's world, pose, object and seed that shapes a trial's trajectory.

    ``capermoma run --world`` and ``capermoma bench`` both turn their flags into a spec's
    ``options`` and read them back with :meth:`from_options`, so the two build the same trial from
    the same seed, and :func:`run_command` writes the ``capermoma run`` line that reproduces a
    campaign's trial. The defaults live here and nowhere else.
    """

    detector: str = DEFAULT_DETECTOR
    detector_params: Mapping[str, Any] = field(default_factory=dict)
    max_sim_time: float = DEFAULT_MAX_SIM_TIME
    tick_rate_hz: float = DEFAULT_TICK_RATE_HZ
    camera_size: tuple[int, int] = DEFAULT_CAMERA_SIZE
    #: the tree to execute (``--main-tree``); ``None``: the file's main tree
    main_tree: str | None = None
    #: root blackboard entries set before the first tick (``--set KEY=VALUE``), as written
    external: Mapping[str, str] = field(default_factory=dict)
    #: the faults to inject (``--faults``), as :func:`capermoma_bt.faults.canonical` writes them; "" for none
    faults: str = ""
    #: the realism steps of sensing and actuation (``--sensing``), as :meth:`capermoma_bt.robot.sensing.Sensing.canonical` writes them
    sensing: str = DEFAULT_SENSING

    @classmethod
    def from_options(cls, options: Mapping[str, Any], *, where: str | None = None) -> TrialSettings:
        """The settings in a spec's options (missing keys take the defaults).

        Raises:
            UserError: an unknown key or a value of the wrong kind (one line, naming ``where``).
        """
        unknown = sorted(set(options) - set(TRIAL_OPTIONS) - set(DESCRIPTIVE_OPTIONS))
        if unknown:
            raise UserError(
                f"unknown trial option(s) {', '.join(map(repr, unknown))}; known: {', '.join(TRIAL_OPTIONS)}",
                where=where,
            )

        def number(key: str, default: float) -> float:
            value = options.get(key, default)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
                raise UserError(f"option {key} must be a positive finite number, not {value!r}", where=where)
            return float(value)

        detector = options.get("detector", DEFAULT_DETECTOR)
        if not isinstance(detector, str) or not detector.strip():
            raise UserError(f"option detector must be a detector plugin's name, not {detector!r}", where=where)
        params = options.get("detector_params") or {}
        if not isinstance(params, dict):
            raise UserError(f"option detector_params must be a JSON object, not {params!r}", where=where)
        camera = options.get("camera_size", list(DEFAULT_CAMERA_SIZE))
        if not (
            isinstance(camera, (list, tuple))
            and len(camera) == 2
            and all(isinstance(v, int) and not isinstance(v, bool) and 8 <= v <= 4096 for v in camera)
        ):
            raise UserError(
                f"option camera_size must be [width, height] in pixels (8..4096), not {camera!r}", where=where
            )
        if options.get("randomize_layout", True) is not True:
            raise UserError(
                "option randomize_layout can only be true: a seeded trial always jitters its world "
                "(the world file's randomize section)",
                where=where,
            )
        main_tree = options.get("main_tree")
        if main_tree is not None and (not isinstance(main_tree, str) or not main_tree.strip()):
            raise UserError(f"option main_tree must be a BehaviorTree ID, not {main_tree!r}", where=where)
        external = options.get("external") or {}
        if not (
            isinstance(external, dict) and all(isinstance(k, str) and isinstance(v, str) for k, v in external.items())
        ):
            raise UserError(f"option external must map blackboard keys to strings, not {external!r}", where=where)
        faults = canonical(
            parse_faults(options.get("faults"), where=f"{where}: option faults" if where else "option faults")
        )
        sensing = parse_sensing(
            options.get("sensing"), where=f"{where}: option sensing" if where else "option sensing"
        ).canonical()
        return cls(
            detector=detector,
            detector_params=dict(params),
            max_sim_time=number("sim_budget_s", DEFAULT_MAX_SIM_TIME),
            tick_rate_hz=number("tick_rate_hz", DEFAULT_TICK_RATE_HZ),
            camera_size=(int(camera[0]), int(camera[1])),
            main_tree=main_tree,
            external=dict(external),
            faults=faults,
            sensing=sensing,
        )

    def to_options(self) -> dict[str, Any]:
        """The options that give these settings (only those that differ from the defaults)."""
        out: dict[str, Any] = {}
        if self.detector != DEFAULT_DETECTOR:
            out["detector"] = self.detector
        if self.detector_params:
            out["detector_params"] = dict(self.detector_params)
        if self.max_sim_time != DEFAULT_MAX_SIM_TIME:
            out["sim_budget_s"] = self.max_sim_time
        if self.tick_rate_hz != DEFAULT_TICK_RATE_HZ:
            out["tick_rate_hz"] = self.tick_rate_hz
        if tuple(self.camera_size) != DEFAULT_CAMERA_SIZE:
            out["camera_size"] = list(self.camera_size)
        if self.main_tree is not None:
            out["main_tree"] = self.main_tree
        if self.external:
            out["external"] = dict(self.external)
        if self.faults:
            out["faults"] = self.faults
        # always written: a spec read back under another default must still name what the trial ran with
        out["sensing"] = self.sensing
        return out


def _shell_path(path: str) -> str:
    """A path as short as it can be written from the current directory."""
    try:
        return (
            os.path.relpath(Path(path).resolve(), Path.cwd())
            if Path(path).resolve().is_relative_to(Path.cwd())
            else str(path)
        )
    except (OSError, ValueError):
        return str(path)


def run_command(spec: TrialSpec) -> str:
    """The ``capermoma run`` line that runs ``spec``'s trial again, tick for tick (campaigns record it).

    Every setting is written out, defaults included, so that the line keeps meaning the same trial
    when a default changes.
    """
    settings = TrialSettings.from_options(spec.options, where=f"trial {spec.trial_id}")
    words = [
        "capermoma",
        "run",
        _shell_path(spec.tree),
        "--world",
        _shell_path(spec.world) if spec.world.endswith((".yaml", ".yml")) else spec.world,
        "--pose",
        str(spec.pose),
    ]
    if spec.object_label is not None:
        words += ["--object", spec.object_label]
    words += ["--seed", str(spec.seed), "--detector", settings.detector]
    if settings.detector_params:
        words += ["--detector-params", json.dumps(dict(settings.detector_params), sort_keys=True)]
    words += [
        "--max-sim-time",
        f"{settings.max_sim_time:g}",
        "--tick-rate",
        f"{settings.tick_rate_hz:g}",
        "--camera",
        f"{settings.camera_size[0]}x{settings.camera_size[1]}",
        "--sensing",
        settings.sensing,
    ]
    if settings.main_tree is not None:
        words += ["--main-tree", settings.main_tree]
    for key, value in sorted(settings.external.items()):
        words += ["--set", f"{key}={value}"]
    if settings.faults:
        words += ["--faults", settings.faults]
    return shlex.join(words)
