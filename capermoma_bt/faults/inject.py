"""Putting faults into a trial: :class:`FaultInjector` builds them from a spec and installs each at
its boundary.

The trial calls, in this order (the only places faults touch the rest of the code):

* :meth:`FaultInjector.install` after the session and the skills' context exist: the camera and
  base faults put a :class:`FaultyRobot` in front of the context's robot, the world faults change
  the simulator, and the injector puts itself into ``context.services`` (:data:`SERVICE`);
* :meth:`FaultInjector.install_tree` once the tree is built (``skill_raise``);
* :meth:`FaultInjector.after_step` after every step of the simulation (late frames, the push);
* :meth:`FaultInjector.metrics` for the result.

Skills meet the injector through two functions that do nothing when no fault is installed:
:func:`wrap_detector` (where the run's detector is made) and :func:`planner_fails` (before the
arm's motion planner is called). A trial without faults builds no injector at all, so its
trajectory is the one it had before faults existed.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from typing import Any, cast

from capermoma_bt.faults.base import Fault, fault_rng
from capermoma_bt.faults.camera import CAMERA_ORDER, CameraChannel, CameraFault, DepthNoise, FrameDelay, FrameDrop
from capermoma_bt.faults.detector import (
    DETECTOR_ORDER,
    DetectorFalsePositive,
    DetectorFault,
    DetectorMiss,
    FaultyDetector,
)
from capermoma_bt.faults.program import PlannerFail, SkillRaise, WheelSlip
from capermoma_bt.faults.spec import FaultSpec, canonical, parse_faults
from capermoma_bt.faults.world import GripFriction, TargetNudge
from capermoma_bt.skilllib.services import FAULTS_SERVICE

#: The key of the injector in ``context.services``.
SERVICE = FAULTS_SERVICE  # the skills find the injector under this service key

#: Fault name -> its class.
FAULT_CLASSES: Mapping[str, type[Fault]] = {
    "detector_miss": DetectorMiss,
    "detector_false_positive": DetectorFalsePositive,
    "depth_noise": DepthNoise,
    "frame_drop": FrameDrop,
    "frame_delay": FrameDelay,
    "grip_friction": GripFriction,
    "target_nudge": TargetNudge,
    "wheel_slip": WheelSlip,
    "planner_fail": PlannerFail,
    "skill_raise": SkillRaise,
}


class FaultInjector:
    """The faults of one trial, each with its own seeded stream.

    Args:
        faults: the faults (from :func:`~capermoma_bt.faults.spec.parse_faults`) or a spec's text.
        seed: the trial's seed: with it, every fault acts at the same moments in every run.
        clock: sim time, for stamping what the faults did.
        target_label: the label false detections carry.
    """

    def __init__(
        self,
        faults: Iterable[FaultSpec] | str,
        *,
        seed: int,
        clock: Callable[[], float],
        target_label: str | None = None,
    ) -> None:
        specs = parse_faults(faults) if isinstance(faults, str) else tuple(faults)
        self.spec = canonical(specs)
        self.clock = clock
        self.target_label = target_label
        self.events: list[str] = []
        self.faults: dict[str, Fault] = {
            s.name: FAULT_CLASSES[s.name](s, fault_rng(seed, s.name), self._recorder(s.name)) for s in specs
        }
        # FAULT_CLASSES builds a CameraFault for each name in CAMERA_ORDER, a DetectorFault for DETECTOR_ORDER's
        self.camera_stages = [cast(CameraFault, self.faults[n]) for n in CAMERA_ORDER if n in self.faults]
        self.detector_stages = [cast(DetectorFault, self.faults[n]) for n in DETECTOR_ORDER if n in self.faults]
        self.channel: CameraChannel | None = None
        self.session: Any = None

    def _recorder(self, name: str) -> Callable[[str], None]:
        def record(text: str) -> None:
            self.events.append(f"{self.clock():.2f} s {name}: {text}")

        return record

    # ---------------------------------------------------------------------------- installing
    def install(self, *, session: Any, context: Any) -> None:
        """Install the faults into a trial's simulation and the skills' context."""
        self.session = session
        context.services[SERVICE] = self
        if self.camera_stages or "wheel_slip" in self.faults:
            context.robot = FaultyRobot(context.robot, self)
        for fault in self.faults.values():
            install = getattr(fault, "install", None)
            if install is not None:
                install(session)

    def install_tree(self, built: Any) -> None:
        """Install the faults that act on the tree's nodes (``skill_raise``)."""
        for fault in self.faults.values():
            hook = getattr(fault, "install_tree", None)
            if hook is not None:
                hook(built)

    def after_step(self, now: float) -> None:
        """After every step of the simulation: frames pass the camera faults, the world faults act."""
        if self.channel is not None:
            self.channel.capture(now)
        for fault in self.faults.values():
            hook = getattr(fault, "after_step", None)
            if hook is not None:
                hook(self.session, now)

    # ---------------------------------------------------------------------------- the boundaries
    def wrap_detector(self, detector: Any) -> Any:
        if not self.detector_stages:
            return detector
        return FaultyDetector(detector, self.detector_stages, label=self.target_label)

    def planner_fails(self, planner: str) -> bool:
        fault = self.faults.get("planner_fail")
        return bool(fault is not None and fault.fails(planner))  # type: ignore[attr-defined]

    # ---------------------------------------------------------------------------- the record
    def metrics(self) -> dict[str, Any]:
        """What results record: the spec, how often each fault acted, and its notable events."""
        return {
            "faults": self.spec,
            "fault_counts": {n: f.count for n, f in self.faults.items()},
            "fault_events": list(self.events[:50]),
        }


class FaultyRobot:
    """The robot as the skills see it under camera and base faults; the rest is the real robot's."""

    def __init__(self, robot: Any, injector: FaultInjector) -> None:
        self._robot = robot
        self._injector = injector
        self._slip = injector.faults.get("wheel_slip")
        if injector.camera_stages:
            injector.channel = CameraChannel(robot.camera_frame, injector.camera_stages)

    def __getattr__(self, name: str) -> Any:
        if name.startswith("_"):
            raise AttributeError(name)
        return getattr(self._robot, name)

    def camera_frame(self):
        channel = self._injector.channel
        return channel.frame(self._robot.now()) if channel is not None else self._robot.camera_frame()

    def set_base_velocity(self, vx: float, vy: float, wz: float) -> None:
        if self._slip is not None:
            vx, vy, wz = self._slip.scale(vx, vy, wz)  # type: ignore[attr-defined]
        self._robot.set_base_velocity(vx, vy, wz)


def install_faults(spec: str | None, *, session: Any, context: Any, seed: int) -> FaultInjector | None:
    """Build and install the faults of ``spec`` into a trial (``None`` when it names none)."""
    faults = parse_faults(spec, where="faults")
    if not faults:
        return None
    injector = FaultInjector(faults, seed=seed, clock=session.now, target_label=context.params.get("target_label"))
    injector.install(session=session, context=context)
    return injector


def wrap_detector(context: Any, detector: Any) -> Any:
    """The run's detector as the skills get it: behind the detector faults when a trial has any."""
    injector = getattr(context, "services", {}).get(SERVICE)
    return injector.wrap_detector(detector) if injector is not None else detector


def planner_fails(services: Mapping[str, Any], planner: str = "arm") -> bool:
    """Whether an injected fault makes this call of ``planner`` fail (``False`` without faults)."""
    injector = services.get(SERVICE)
    return bool(injector is not None and injector.planner_fails(planner))
