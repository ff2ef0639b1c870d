# capermoma_bt tree file; the format is described in docs/tree-files.md
main_tree: CaPerMoMa
include: [place.yaml]
trees:
  CaPerMoMa:
    root:
      Sequence:
        name: CaPerMoMa
        children:
          - Explore: {name: Explore, target_point: "{target_point}"}
          # the target not seen for 10 s on the way (hidden behind the clutter from the approach goal):
          # search for it here and from spots around where it was, then approach and map it
          - Fallback:
              name: MapOrSearch
              children:
                - SubTree:
                    ID: ApproachAndMap
                    name: ApproachAndMap
                    target_point: "{target_point}"
                    reset: false
                    target_cloud: "{target_cloud}"
                    scene_cloud: "{scene_cloud}"
                - Sequence:
                    name: SearchAndMapFirst
                    children:
                      - SearchTarget: {name: SearchFirst, target_point: "{target_point}"}
                      - Fallback:
                          name: MapFirstFoundOrHere
                          children:
                            - SubTree:
                                ID: ApproachAndMap
                                name: MapFirstFound
                                target_point: "{target_point}"
                                reset: false
                                target_cloud: "{target_cloud}"
                                scene_cloud: "{scene_cloud}"
                            - MapObject:
                                name: MapFirstHere
                                reset: false
                                min_points: 150
                                target_cloud: "{target_cloud}"
                                scene_cloud: "{scene_cloud}"
          - SubTree:
              ID: GraspWithRecovery
              name: Grasp
              target_point: "{target_point}"
              mode: reachability
              target_cloud: "{target_cloud}"
              scene_cloud: "{scene_cloud}"
              grasp: "{grasp}"
              support_height: "{support_height}"
              held_grasp: "{held_grasp}"
          - SubTree: {ID: PlaceObject, name: PlaceObject, grasp: "{held_grasp}", support_height: "{support_height}"}
  ApproachAndMap:
    root:
      Parallel:
        name: GazeApproachMap
        success_count: 2
        failure_count: 1
        children:
          - Gaze: {name: Gaze, target_point: "{target_point}"}
          - Approach: {name: Approach, target_point: "{target_point}", new_view: "{reset}"}
          - MapObject:
              name: MapObject
              reset: "{reset}"
              min_points: 150
              target_cloud: "{target_cloud}"
              scene_cloud: "{scene_cloud}"
  GraspWithRecovery:
    root:
      Sequence:
        name: GraspWithRecovery
        children:
          - Fallback:
              name: GraspsOrRemap
              children:
                - SynthesizeGrasps:
                    name: SynthesizeGrasps
                    target_cloud: "{target_cloud}"
                    scene_cloud: "{scene_cloud}"
                    grasps: "{grasps}"
                    support_height: "{support_height}"
                - RetryUntilSuccessful:
                    name: RemapForGraspsAgain
                    num_attempts: 3
                    children:
                      - SubTree:
                          ID: Remap
                          name: RemapForGrasps
                          target_point: "{target_point}"
                          target_cloud: "{target_cloud}"
                          scene_cloud: "{scene_cloud}"
                          grasps: "{grasps}"
                          failures: "{failures}"
                          support_height: "{support_height}"
          - ClearGraspFailures: {name: ClearFailures, failures: "{failures}"}
          - Script: {name: GripForce, code: "grip_force := 12.0"}
          - RecoveryNode:
              name: RemapWhenExhausted
              number_of_retries: 3
              children:
                - RetryUntilSuccessful:
                    name: Attempts
                    num_attempts: 4
                    children:
                      - Sequence:
                          name: Attempt
                          children:
                            - PlanBasePlacement:
                                name: PlanBasePlacement
                                grasps: "{grasps}"
                                failures: "{failures}"
                                mode: "{mode}"
                                base_goal: "{base_goal}"
                                grasp: "{grasp}"
                                grasp_index: "{grasp_index}"
                                arm_seed: "{arm_seed}"
                            - MoveToPlacement: {name: MoveToPlacement, goal: "{base_goal}"}
                            - Fallback:
                                name: GraspOrRecover
                                children:
                                  - GraspObject:
                                      name: GraspObject
                                      grasp: "{grasp}"
                                      arm_seed: "{arm_seed}"
                                      support_height: "{support_height}"
                                      force: "{grip_force}"
                                      held_grasp: "{held_grasp}"
                                      failure: "{failure}"
                                  - ForceFailure:
                                      name: ThenRetry
                                      children:
                                        - Sequence:
                                            name: Recover
                                            children:
                                              - StowArm: {name: StowArm}
                                              - NoteGraspFailure:
                                                  name: NoteFailure
                                                  failure: "{failure}"
                                                  grasp_index: "{grasp_index}"
                                                  base_goal: "{base_goal}"
                                                  failures: "{failures}"
                                              # it slid out of the fingers: squeeze harder from now on, 30 N, then the limit 40 N
                                              - Script:
                                                  name: FirmerAfterSlip
                                                  code: "grip_force := failure == 'slipped' ? grip_force + 18.0 : grip_force"
                                              - Script:
                                                  name: GripLimit
                                                  code: "grip_force := grip_force > 40.0 ? 40.0 : grip_force"
                                              - Fallback:
                                                  name: ByCause
                                                  children:
                                                    - FailureIs:
                                                        name: WrongPlacement
                                                        failure: "{failure}"
                                                        one_of: "ik_failed,plan_failed,collision"
                                                    - SubTree:
                                                        ID: Remap
                                                        name: Remap
                                                        target_point: "{target_point}"
                                                        target_cloud: "{target_cloud}"
                                                        scene_cloud: "{scene_cloud}"
                                                        grasps: "{grasps}"
                                                        failures: "{failures}"
                                                        support_height: "{support_height}"
                # a re-map that fails (no grasp from this view, no approach goal free) is tried again from another
                - RetryUntilSuccessful:
                    name: RemapUntilMapped
                    num_attempts: 3
                    children:
                      - SubTree:
                          ID: Remap
                          name: RemapAll
                          target_point: "{target_point}"
                          target_cloud: "{target_cloud}"
                          scene_cloud: "{scene_cloud}"
                          grasps: "{grasps}"
                          failures: "{failures}"
                          support_height: "{support_height}"
  Remap:
    root:
      Sequence:
        name: Remap
        children:
          - StowArm: {name: Stow, retreat: 0.0}
          # not where it was (it fell and rolled away: target_lost): search for it from here, floor included
          - Fallback:
              name: RemapOrSearch
              children:
                - SubTree:
                    ID: ApproachAndMap
                    name: RemapObject
                    target_point: "{target_point}"
                    reset: true
                    target_cloud: "{target_cloud}"
                    scene_cloud: "{scene_cloud}"
                - Sequence:
                    name: SearchAndMap
                    children:
                      - SearchTarget: {name: SearchTarget, target_point: "{target_point}"}
                      # no approach goal free (against a wall, beside furniture): map it from where it was found
                      - Fallback:
                          name: MapFoundOrHere
                          children:
                            - SubTree:
                                ID: ApproachAndMap
                                name: MapFound
                                target_point: "{target_point}"
                                reset: false
                                target_cloud: "{target_cloud}"
                                scene_cloud: "{scene_cloud}"
                            - MapObject:
                                name: MapHere
                                reset: false
                                min_points: 150
                                target_cloud: "{target_cloud}"
                                scene_cloud: "{scene_cloud}"
          - SynthesizeGrasps:
              name: Resynthesize
              target_cloud: "{target_cloud}"
              scene_cloud: "{scene_cloud}"
              grasps: "{grasps}"
              support_height: "{support_height}"
          - ClearGraspFailures: {name: ClearFailures, failures: "{failures}"}
