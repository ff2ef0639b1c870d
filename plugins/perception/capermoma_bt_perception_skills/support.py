"""What the perception and manipulation skills share: the world model, the kinematics, driving.

Everything is kept in ``context.services`` (one per run), created on first use; nothing global.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from capermoma_bt.faults import wrap_detector
from capermoma_bt.framework.registry import load_group
from capermoma_bt.perception.detection import Detector
from capermoma_bt.perception.world_model import WorldModel
from capermoma_bt.planning.navigator import Navigator, NavStatus, NavStep

WORLD_MODEL = "world_model"
KINEMATICS = "kinematics"
DETECTOR_GROUP = "capermoma_bt.detectors"


class SkillSetupError(RuntimeError):
    """A run-wide setting a skill needs is missing or wrong."""


def make_detector(context: Any, labels: list[str] | None = None) -> Detector:
    """The detector named by ``context.params['detector']`` (default ``oracle``) from the plugin group."""
    name = context.params.get("detector", "oracle")
    entries = load_group(DETECTOR_GROUP, Detector)
    if name not in entries:
        raise SkillSetupError(f"detector '{name}' is not installed (installed: {', '.join(entries) or 'none'})")
    params = dict(context.params.get("detector_params", {}))
    # a trial with detector faults gets the detector behind them (docs/faults.md); else it as it is
    return wrap_detector(context, entries[name].obj(labels=labels, rng=context.rng, **params))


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
        from capermoma_bt.planning.kinematics import HsrKinematics
        kin = HsrKinematics(skill.robot.urdf_path() if hasattr(skill.robot, "urdf_path") else None)
        skill.services[KINEMATICS] = kin
    return kin


class Driver:
    """Sends a :class:`Navigator`'s commands to the robot, one tick at a time."""

    def __init__(self, skill: Any, navigator: Navigator) -> None:
        self.skill = skill
        self.navigator = navigator
        self._last_t: float | None = None
        skill.robot.clear_base_contact()

    def tick(self, model: WorldModel) -> NavStep:
        robot = self.skill.robot
        now = self.skill.now()
        dt = 0.1 if self._last_t is None else max(now - self._last_t, 1e-3)
        self._last_t = now
        contact = bool(robot.base_in_contact())
        if contact:
            robot.clear_base_contact()
        step = self.navigator.step(now, robot.base_pose(), model.blocked(), model.resolution, model.origin, dt,
                                   base_contact=contact, blocked_hard=model.blocked(hard=True))
        if step.status is NavStatus.RUNNING:
            robot.set_base_velocity(*step.command)
        else:
            robot.stop_base()
        return step


def wrap(angle: float) -> float:
    return math.atan2(math.sin(angle), math.cos(angle))


def xy(point: Any) -> np.ndarray:
    return np.asarray(point, dtype=float).reshape(-1)[:2]
