# The demonstration tree (the same tree as trees/demo.xml): a patrol of the room on the stand-in robot.
# Run it with: capermoma demo   (or capermoma run trees/demo.yaml)
# Leg2 gets too little time on purpose: its Timeout fails MoveBase, the RecoveryNode runs the
# recovery and tries again, and the patrol goes on from there.
# capermoma_bt tree file; the format is described in docs/tree-files.md
main_tree: Demo
trees:
  Demo:
    root:
      Sequence:
        name: Demo
        children:
          - Log: {message: patrol starts}
          - SetBlackboard: {output_key: mode, value: patrol}
          - Parallel:
              name: Prepare
              success_count: -1
              failure_count: 1
              children:
                - MoveJoints: {name: CarryPose, targets: "arm_lift_joint=0.2;arm_flex_joint=-0.4;head_tilt_joint=-0.3"}
                - OpenGripper: {name: Open, width: 0.1}
          - SubTree: {ID: GoTo, name: Leg1, x: 1.5, y: 0.0, theta: 0.0, timeout_msec: 20000, pose: "{pose}"}
          - SubTree: {ID: GoTo, name: Leg2, x: 1.5, y: 1.8, theta: 1.57, timeout_msec: 5000, pose: "{pose}"}
          - SubTree: {ID: GoTo, name: Leg3, x: -1.0, y: 1.8, theta: 3.14, timeout_msec: 20000, pose: "{pose}"}
          - Fallback:
              name: CheckMode
              children:
                - CheckBlackboard: {name: StillPatrolling, key: "{mode}", equals: inspect}
                - Delay:
                    delay_msec: 500
                    children:
                      - Log: {message: "mode is not inspect: going home"}
          - SubTree: {ID: GoTo, name: Home, x: 0.0, y: 0.0, theta: 0.0, timeout_msec: 30000, pose: "{pose}"}
          - CloseGripper: {name: Close, width: "{grip_width}"}
          - Log: {message: patrol done}
  GoTo:
    root:
      RecoveryNode:
        name: DriveOrRecover
        number_of_retries: 1
        children:
          - Timeout:
              msec: "{timeout_msec}"
              children:
                - MoveBase: {x: "{x}", y: "{y}", theta: "{theta}", final_pose: "{pose}"}
          - Sequence:
              name: Recover
              children:
                - Log: {message: "leg failed: pausing, then trying again"}
                - Wait: {seconds: 1.0}
