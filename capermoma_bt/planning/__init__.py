"""capermoma_bt.planning: motion algorithms over numpy, pinocchio and OMPL (no tree, no simulator).

- :mod:`~capermoma_bt.planning.navigation`: base paths on an occupancy grid (OMPL RRTConnect,
  shortcutting, Chaikin smoothing), grid distances, and the omnidirectional path follower.
- :mod:`~capermoma_bt.planning.kinematics`: :class:`HsrKinematics`, FK/Jacobians/limits of our
  HSR model with the torso mimic enforced.
- :mod:`~capermoma_bt.planning.head`: pan/tilt that put a point on the camera's optical axis.
- :mod:`~capermoma_bt.planning.ik`: whole-body damped-least-squares IK.
- :mod:`~capermoma_bt.planning.arm_motion`: OMPL joint-space planning, time parameterisation
  at the joint velocity limits, straight Cartesian palm moves.

See docs/planning.md.
"""
