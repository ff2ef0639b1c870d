"""The run's long-lived helpers of skills: world model, detector, kinematics, reachability map.

Each is created on first use and kept in ``context.services`` under a fixed key (one per run).
"""

from __future__ import annotations

from typing import Any

from capermoma_bt.framework.registry import load_group
from capermoma_bt.framework.skill import Skill
from capermoma_bt.perception.detection import Detector
from capermoma_bt.perception.world_model import WorldModel
from capermoma_bt.planning.kinematics import HsrKinematics
from capermoma_bt.reachability import default_map

WORLD_MODEL = "world_model"
KINEMATICS = "kinematics"
REACHABILITY_MAP = "reachability_map"
DETECTOR_GROUP = "capermoma_bt.detectors"


class SkillSetupError(RuntimeError):
    """A run-wide setting a skill needs is missing or wrong."""


#: The service under which a trial's fault injector (:mod:`capermoma_bt.faults`, docs/faults.md) offers
#: itself to the skills; a run without faults has none. Skills reach it only through the two helpers
#: below, so no plugin imports the injection machinery (or the simulator behind it).
FAULTS_SERVICE = "faults"


def behind_faults(context: Any, detector: Detector) -> Detector:
    """The run's detector as the skills get it: behind the injected detector faults, if the trial has any."""
    injector = context.services.get(FAULTS_SERVICE)
    return injector.wrap_detector(detector) if injector is not None else detector


def planner_fails(services: Any, planner: str = "arm") -> bool:
    """Whether an injected ``planner_fail`` fault makes this call of ``planner`` fail (False without faults)."""
    injector = (services or {}).get(FAULTS_SERVICE)
    return bool(injector is not None and injector.planner_fails(planner))


def make_detector(context: Any, labels: list[str] | None = None) -> Detector:
    """The detector named by ``context.params['detector']`` (default ``oracle``) from the plugin group."""
    name = context.params.get("detector", "oracle")
    entries = load_group(DETECTOR_GROUP, Detector)
    if name not in entries:
        raise SkillSetupError(f"detector '{name}' is not installed (installed: {', '.join(entries) or 'none'})")
    params = dict(context.params.get("detector_params", {}))
    # a trial with detector faults gets the detector behind them (docs/faults.md); else it as it is
    return behind_faults(context, entries[name].obj(labels=labels, rng=context.rng, **params))


def world_model(skill: Any, target_label: str | None = None) -> WorldModel:
    """The run's world model, created on first use."""
    services = skill.services
    model = services.get(WORLD_MODEL)
    if model is None:
        context = skill.context
        label = target_label or context.params.get("target_label")
        if not label:
            raise SkillSetupError("no target label: set the skill's target_label port or the run's target")
        robot = skill.robot
        self_filter = getattr(robot, "self_mask", None)
        model = WorldModel(label, make_detector(context, [label]), self_filter=self_filter)
        services[WORLD_MODEL] = model
    return model


class PerceivingSkill(Skill):
    """A skill that works on the run's world model: it starts the model when the tree is built.

    The perception stack (the world model and its detector) starts with the run, as on a real robot,
    not inside the time of the first stage that uses it.
    """

    def setup(self, context: Any) -> None:
        world_model(self)


class HeadSkill(PerceivingSkill):
    """A perceiving skill that points the head: it loads the kinematics with the run as well.

    On :meth:`start` it holds the run's world model in ``self.model`` and the kinematics in ``self.kin``;
    a subclass that starts more calls ``super().start()`` first.
    """

    def setup(self, context: Any) -> None:
        super().setup(context)
        kinematics(self)

    def start(self) -> None:
        self.model = world_model(self)
        self.kin = kinematics(self)


def sense(skill: Any, model: WorldModel | None = None) -> WorldModel:
    """Fold the robot's present camera frame and laser scan into the world model (once per stamp)."""
    model = model or world_model(skill)
    robot = skill.robot
    frame = robot.camera_frame()
    if model.stamp is None or frame.stamp > model.stamp:
        model.update(frame, robot.laser_scan(), robot.base_pose())
    return model


def kinematics(skill: Any):
    """The run's pinocchio model of the HSR (loaded once)."""
    kin = skill.services.get(KINEMATICS)
    if kin is None:
        kin = HsrKinematics(skill.robot.urdf_path() if hasattr(skill.robot, "urdf_path") else None)
        skill.services[KINEMATICS] = kin
    return kin


def reachability_map(skill: Any):
    """The run's inverse reachability map (shipped, cached, or built once and cached), loaded once."""
    rmap = skill.services.get(REACHABILITY_MAP)
    if rmap is None:
        rmap = default_map()
        skill.services[REACHABILITY_MAP] = rmap
    return rmap
