"""capermoma_bt.planning: motion algorithms over numpy, pinocchio and OMPL (no tree, no simulator).

- :mod:`~capermoma_bt.planning.navigation`: base paths on an occupancy grid (OMPL RRTConnect) and
  grid distances; :mod:`~capermoma_bt.planning.path2d` (the path and its grid checks),
  :mod:`~capermoma_bt.planning.path_smoothing` (shortcutting, Chaikin smoothing),
  :mod:`~capermoma_bt.planning.path_follower` (the omnidirectional path follower),
  :mod:`~capermoma_bt.planning.work_budget` (OMPL stopping on work done, and its seeding).
- :mod:`~capermoma_bt.planning.navigator`: plan, follow, replan on a changing map.
- :mod:`~capermoma_bt.planning.execution`: joint paths and base motions carried out on the robot
  interface, one tick at a time (trajectory executor, base driver, base mover).
- :mod:`~capermoma_bt.planning.grasp_motion`: the motion to a grasp (pre-grasp IK, approach,
  collision-free path) and to a put-down.
- :mod:`~capermoma_bt.planning.postures`: the arm's stow and carry postures.
- :mod:`~capermoma_bt.planning.kinematics`: :class:`HsrKinematics`, FK/Jacobians/limits of our
  HSR model with the torso mimic enforced.
- :mod:`~capermoma_bt.planning.head`: pan/tilt that put a point on the camera's optical axis.
- :mod:`~capermoma_bt.planning.ik`: whole-body damped-least-squares IK.
- :mod:`~capermoma_bt.planning.arm_motion`: OMPL joint-space planning, time parameterisation
  at the joint velocity limits, straight Cartesian palm moves.

See docs/planning.md.
"""
