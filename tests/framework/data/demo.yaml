# capermoma_bt tree file; the format is described in docs/tree-files.md
# The same tree as demo.xml: explore until the object is seen, then approach and grasp it, with retries.
main_tree: Fetch
trees:
  Fetch:
    root:
      Sequence:
        name: fetch
        children:
          - SetBlackboard: {value: apple, output_key: "{target}"}
          - Timeout:
              msec: 300000
              children:
                - ReactiveFallback:
                    name: find
                    children:
                      - IsDetected: {label: "{target}"}
                      - Parallel:
                          success_count: 1
                          failure_count: 1
                          children:
                            - Explore: {target_label: "{target}", min_score: 0.6, target_pose: "{object_pose}"}
                            - KeepRunningUntilFailure:
                                - LookAround
          - RetryUntilSuccessful:
              num_attempts: 3
              children:
                - SubTree: {ID: ApproachAndGrasp, name: grasp, pose: "{object_pose}"}
          - Delay:
              delay_msec: 500
              children:
                - ForceSuccess:
                    - Lift: {height: 0.08}
  ApproachAndGrasp:
    ports:
      pose: {direction: input, description: where the object is}
      tolerance: {direction: input, default: 0.05, description: "how close the base must get, in metres"}
      grasp: {direction: output, description: the grasp executed}
    root:
      RecoveryNode:
        number_of_retries: 2
        children:
          - SequenceWithMemory:
              - Approach: {goal: "{pose}", tolerance: "{tolerance}"}
              - GraspObject: {target_pose: "{pose}", grasp: "{grasp}"}
          - Inverter:
              - AlwaysFailure
