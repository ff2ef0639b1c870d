"""capermoma_bt.skilllib: what skills share, as a public API any plugin may use.

Skills are thin: they read their ports, call an algorithm (``grasping``, ``planning``, ``perception``,
``reachability``), command the robot and write their ports. What several skills need besides
(the run's world model, the kinematics, the reachability map, small checks of the robot's state)
lives here, created on first use and kept in ``context.services`` (one per run); nothing global.
A plugin imports this module, never another plugin.

- :mod:`~capermoma_bt.skilllib.services`: :func:`world_model`, :func:`sense`, :func:`make_detector`,
  :class:`PerceivingSkill` (a skill whose world model starts with the run),
  :class:`HeadSkill` (one that points the head, with the kinematics as well), :func:`kinematics`, :func:`reachability_map`.
- :mod:`~capermoma_bt.skilllib.robot_state`: :func:`holding`, :func:`look_at`, :func:`drive`,
  :func:`base_path_field`, :func:`rank_base_placements`, and the footprint a base placement is checked with.
- :mod:`~capermoma_bt.skilllib.ports`: the ports several skills share (``TARGET_POINT``, ``GRASPS``,
  ``GOAL`` ...), declared once so that a port means the same in every skill.
- :mod:`~capermoma_bt.skilllib.grasp_sensing`: held, missed, slipped and released, by contact ids or
  (``--sensing grasp_sensing``) from the hand's width and effort and the wrist force sensor.

Layer: above the framework and the algorithm packages, below the plugins (skills).
"""

from capermoma_bt.skilllib.grasp_sensing import (
    HOLD_MONITOR,
    closed_on_object,
    creep_report,
    creep_since_lift,
    fingers_on_something,
    grasp_sensing_on,
    hand_reading,
    hand_released,
    held_body,
    lifted_object,
    ready_to_tare,
    still_holding,
    tare_wrist,
    weighed_grip,
)
from capermoma_bt.skilllib.robot_state import (
    EMPTY_WIDTH,
    PLACEMENT_FOOTPRINT,
    base_path_field,
    drive,
    holding,
    look_at,
    rank_base_placements,
)
from capermoma_bt.skilllib.services import (
    DETECTOR_GROUP,
    KINEMATICS,
    REACHABILITY_MAP,
    WORLD_MODEL,
    HeadSkill,
    PerceivingSkill,
    SkillSetupError,
    kinematics,
    make_detector,
    reachability_map,
    sense,
    world_model,
)

__all__ = [
    "DETECTOR_GROUP",
    "EMPTY_WIDTH",
    "HOLD_MONITOR",
    "KINEMATICS",
    "PLACEMENT_FOOTPRINT",
    "REACHABILITY_MAP",
    "WORLD_MODEL",
    "HeadSkill",
    "PerceivingSkill",
    "SkillSetupError",
    "base_path_field",
    "closed_on_object",
    "drive",
    "fingers_on_something",
    "grasp_sensing_on",
    "creep_since_lift",
    "hand_reading",
    "hand_released",
    "held_body",
    "holding",
    "kinematics",
    "lifted_object",
    "look_at",
    "make_detector",
    "reachability_map",
    "rank_base_placements",
    "ready_to_tare",
    "sense",
    "creep_report",
    "still_holding",
    "weighed_grip",
    "tare_wrist",
    "world_model",
]
