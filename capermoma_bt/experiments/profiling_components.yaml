# The components `capermoma bench speed` times (capermoma_bt.experiments.profiling reads this file once,
# into COMPONENTS), outermost first; each call is timed once, for the innermost component running.
# A component: its name (the JSON key), a label (what it is, for the table) and its targets:
# "module:Qualified.name" of the functions or methods whose time it counts (a module-level function
# is wrapped in every module that imported it by name). The first, setup, holds what no other claims.

- name: setup
  label: "trial setup and judging (world, tree build, oracle bound, map picture)"
  targets:
    - capermoma_bt.experiments.trial:run_spec
- name: runner
  label: "runner loop (tick records, blackboard writes, bookkeeping)"
  targets:
    - capermoma_bt.framework.runner:run_built
- name: tree
  label: "tree tick: control nodes, decorators, blackboard"
  targets:
    - py_trees.trees:BehaviourTree.tick
- name: skills
  label: "skills' own code (start, step, stop)"
  targets:
    - capermoma_bt.framework.skill:SkillNode._call
- name: tick_log
  label: "tick-log writing (JSON lines)"
  targets:
    - capermoma_bt.framework.ticklog:TickLogWriter.write
- name: observer
  label: "ground truth sampling and trajectory digest"
  targets:
    - capermoma_bt.experiments.observer:TrialObserver.step
- name: physics
  label: "physics step (PyBullet)"
  targets:
    - capermoma_bt.sim.session:SimSession.step
- name: controllers
  label: "robot controllers (base, joints, gripper)"
  targets:
    - capermoma_bt.sim.robot:SimRobot.control_step
    - capermoma_bt.sim.robot:SimRobot.after_physics_step
- name: render
  label: "head camera render (RGB-D)"
  targets:
    - capermoma_bt.sim.rendering:HeadCamera.frame
    - capermoma_bt.sim.rendering:HeadCamera.skip
- name: laser
  label: "base laser scan"
  targets:
    - capermoma_bt.sim.rendering:BaseLaser.scan
- name: detector
  label: "object detector"
  targets:
    - capermoma_bt.perception.oracle:OracleDetector.detect
    - capermoma_bt.perception.color:ColorDetector.detect
    - capermoma_bt.perception.learned:LearnedDetector.detect
- name: world_model
  label: "world model update (occupancy, tracking)"
  targets:
    - capermoma_bt.perception.world_model:WorldModel.update
- name: tsdf
  label: "TSDF integration and clouds"
  targets:
    - capermoma_bt.mapping.tsdf:TargetMapper.integrate
    - capermoma_bt.mapping.tsdf:TargetMapper.integrate_scene
    - capermoma_bt.mapping.tsdf:TargetMapper.target_cloud
    - capermoma_bt.mapping.tsdf:TargetMapper.scene_cloud
    - capermoma_bt.mapping.tsdf:TargetMapper.observed_surface
- name: nbv
  label: "next-best-view search"
  targets:
    - capermoma_bt.mapping.nbv:next_best_view
- name: grasp_synthesis
  label: "grasp synthesis"
  targets:
    - capermoma_bt.grasping.candidates:synthesize_grasps_detailed
- name: placement
  label: "base placement (reachability map)"
  targets:
    - capermoma_bt.reachability.placement:place_base
    - capermoma_bt.reachability.place_spots:region_spots
    - capermoma_bt.reachability.place_spots:free_spots
    - capermoma_bt.reachability.place_spots:stop_near
- name: nav_planner
  label: "path planning (base)"
  targets:
    - capermoma_bt.planning.navigation:plan_path_result
    - capermoma_bt.planning.navigation:grid_distance
- name: nav_follow
  label: "path following (base)"
  targets:
    - capermoma_bt.planning.navigator:Navigator.step
- name: arm_planner
  label: "arm motion planning and IK"
  targets:
    - capermoma_bt.planning.grasp_motion:plan_grasp_motion
    - capermoma_bt.planning.grasp_motion:plan_place_motion
    - capermoma_bt.planning.grasp_motion:plan_carry_fold
    - capermoma_bt.planning.arm_motion:plan_joint_path
    - capermoma_bt.planning.ik:solve_ik
