"""capermoma_bt skills for the manipulation half of the pipeline (thesis §4.2.7-4.2.9) and its recovery.

Skills (entry-point group ``capermoma_bt.skills``): SynthesizeGrasps, PlanBasePlacement, MoveToPlacement,
GraspObject, StowArm, PlaceObject, NoteGraspFailure, ClearGraspFailures, FailureIs. See docs/manipulation.md.
"""

#: The failure reasons GraspObject writes to its ``failure`` port (thesis ch. 5 failure modes).
GRASP_FAILURES = ("ik_failed", "plan_failed", "collision", "missed", "slipped", "object_moved")
