<?xml version="1.0" encoding="UTF-8"?>
<!-- The whole CAPerMoMa pipeline (thesis §4.2), explore to place, with recovery:
     explore until the target is seen; gaze at it while approaching and mapping it (searching for it
     when it is lost on the way); synthesise grasps;
     choose a base placement with the inverse reachability map, drive there, grasp and lift, recovering
     from failed attempts (see GraspWithRecovery); then carry the object to the place target and put it down.
     Run it with: capermoma run trees/capermoma.xml, world scenario1, pose 0 (see docs/manipulation.md). -->
<root BTCPP_format="4" main_tree_to_execute="CaPerMoMa">
  <include path="place.xml"/>
  <BehaviorTree ID="CaPerMoMa">
    <Sequence name="CaPerMoMa">
      <Explore name="Explore" target_point="{target_point}"/>
      <!-- the target not seen for 10 s on the way (hidden behind the clutter from the approach goal):
           search for it here and from spots around where it was, then approach and map it -->
      <Fallback name="MapOrSearch">
        <SubTree ID="ApproachAndMap" name="ApproachAndMap" target_point="{target_point}" reset="false"
                 target_cloud="{target_cloud}" scene_cloud="{scene_cloud}"/>
        <Sequence name="SearchAndMapFirst">
          <SearchTarget name="SearchFirst" target_point="{target_point}"/>
          <Fallback name="MapFirstFoundOrHere">
            <SubTree ID="ApproachAndMap" name="MapFirstFound" target_point="{target_point}" reset="false"
                     target_cloud="{target_cloud}" scene_cloud="{scene_cloud}"/>
            <MapObject name="MapFirstHere" reset="false" min_points="150" target_cloud="{target_cloud}"
                       scene_cloud="{scene_cloud}"/>
          </Fallback>
        </Sequence>
      </Fallback>
      <SubTree ID="GraspWithRecovery" name="Grasp" target_point="{target_point}" mode="reachability"
               target_cloud="{target_cloud}" scene_cloud="{scene_cloud}" grasp="{grasp}"
               support_height="{support_height}" held_grasp="{held_grasp}"/>
      <SubTree ID="PlaceObject" name="PlaceObject" grasp="{held_grasp}" support_height="{support_height}"/>
    </Sequence>
  </BehaviorTree>

  <!-- Gaze never succeeds: the Parallel ends when Approach and MapObject have both succeeded. -->
  <BehaviorTree ID="ApproachAndMap">
    <Parallel name="GazeApproachMap" success_count="2" failure_count="1">
      <Gaze name="Gaze" target_point="{target_point}"/>
      <Approach name="Approach" target_point="{target_point}" new_view="{reset}"/>
      <MapObject name="MapObject" reset="{reset}" min_points="150" target_cloud="{target_cloud}" scene_cloud="{scene_cloud}"/>
    </Parallel>
  </BehaviorTree>

  <!-- Grasp candidates, then up to 4 attempts: each plans a base placement (skipping what failed), drives
       there and grasps. A failed attempt stows the arm and notes the failure: a wrong placement (ik_failed,
       plan_failed, collision) makes the next attempt re-plan the placement; any other failure (missed,
       slipped, object_moved: the object may have moved) re-maps the object and synthesises new grasps
       first; after a slip, every later attempt closes the hand with 30 N instead of 12 N, after a second one
       with the gripper's 40 N. When all attempts fail, the RecoveryNode re-maps (up to 3 times when a re-map
       fails) and re-synthesises and tries again, three times. -->
  <BehaviorTree ID="GraspWithRecovery">
    <Sequence name="GraspWithRecovery">
      <!-- no grasp from this view: look again from another approach goal, then synthesise anew (3 views) -->
      <Fallback name="GraspsOrRemap">
        <SynthesizeGrasps name="SynthesizeGrasps" target_cloud="{target_cloud}" scene_cloud="{scene_cloud}"
                          grasps="{grasps}" support_height="{support_height}"/>
        <RetryUntilSuccessful name="RemapForGraspsAgain" num_attempts="3">
          <SubTree ID="Remap" name="RemapForGrasps" target_point="{target_point}" target_cloud="{target_cloud}"
                   scene_cloud="{scene_cloud}" grasps="{grasps}" failures="{failures}"
                   support_height="{support_height}"/>
        </RetryUntilSuccessful>
      </Fallback>
      <ClearGraspFailures name="ClearFailures" failures="{failures}"/>
      <Script name="GripForce" code="grip_force := 12.0"/>
      <RecoveryNode name="RemapWhenExhausted" number_of_retries="3">
        <RetryUntilSuccessful name="Attempts" num_attempts="4">
          <Sequence name="Attempt">
            <PlanBasePlacement name="PlanBasePlacement" grasps="{grasps}" failures="{failures}" mode="{mode}"
                               base_goal="{base_goal}" grasp="{grasp}" grasp_index="{grasp_index}"
                               arm_seed="{arm_seed}"/>
            <MoveToPlacement name="MoveToPlacement" goal="{base_goal}"/>
            <Fallback name="GraspOrRecover">
              <GraspObject name="GraspObject" grasp="{grasp}" arm_seed="{arm_seed}" support_height="{support_height}"
                           force="{grip_force}" held_grasp="{held_grasp}" failure="{failure}"/>
              <ForceFailure name="ThenRetry">
                <Sequence name="Recover">
                  <StowArm name="StowArm"/>
                  <NoteGraspFailure name="NoteFailure" failure="{failure}" grasp_index="{grasp_index}"
                                    base_goal="{base_goal}" failures="{failures}"/>
                  <!-- it slid out of the fingers: squeeze harder from now on, 30 N, then the gripper's limit 40 N -->
                  <Script name="FirmerAfterSlip" code="grip_force := failure == 'slipped' ? grip_force + 18.0 : grip_force"/>
                  <Script name="GripLimit" code="grip_force := grip_force > 40.0 ? 40.0 : grip_force"/>
                  <Fallback name="ByCause">
                    <FailureIs name="WrongPlacement" failure="{failure}" one_of="ik_failed,plan_failed,collision"/>
                    <SubTree ID="Remap" name="Remap" target_point="{target_point}" target_cloud="{target_cloud}"
                             scene_cloud="{scene_cloud}" grasps="{grasps}" failures="{failures}"
                             support_height="{support_height}"/>
                  </Fallback>
                </Sequence>
              </ForceFailure>
            </Fallback>
          </Sequence>
        </RetryUntilSuccessful>
        <!-- a re-map that fails (no grasp from this view, no approach goal free) is tried again from another -->
        <RetryUntilSuccessful name="RemapUntilMapped" num_attempts="3">
          <SubTree ID="Remap" name="RemapAll" target_point="{target_point}" target_cloud="{target_cloud}"
                   scene_cloud="{scene_cloud}" grasps="{grasps}" failures="{failures}"
                   support_height="{support_height}"/>
        </RetryUntilSuccessful>
      </RecoveryNode>
    </Sequence>
  </BehaviorTree>

  <!-- Forget the target's map, map it again while approaching it anew, and synthesise new grasps.
       A target that is not where it was (it slipped, fell off the table and rolled away: MapObject fails
       with target_lost) is searched for from where the robot stands, the floor included, then approached
       and mapped where it lies. -->
  <BehaviorTree ID="Remap">
    <Sequence name="Remap">
      <StowArm name="Stow" retreat="0.0"/>
      <Fallback name="RemapOrSearch">
        <SubTree ID="ApproachAndMap" name="RemapObject" target_point="{target_point}" reset="true"
                 target_cloud="{target_cloud}" scene_cloud="{scene_cloud}"/>
        <Sequence name="SearchAndMap">
          <SearchTarget name="SearchTarget" target_point="{target_point}"/>
          <!-- where no approach goal is free (against a wall, beside furniture), map it from where it was
               found: the base placement then plans on the tight grid, closer than an approach goal -->
          <Fallback name="MapFoundOrHere">
            <SubTree ID="ApproachAndMap" name="MapFound" target_point="{target_point}" reset="false"
                     target_cloud="{target_cloud}" scene_cloud="{scene_cloud}"/>
            <MapObject name="MapHere" reset="false" min_points="150" target_cloud="{target_cloud}"
                       scene_cloud="{scene_cloud}"/>
          </Fallback>
        </Sequence>
      </Fallback>
      <SynthesizeGrasps name="Resynthesize" target_cloud="{target_cloud}" scene_cloud="{scene_cloud}"
                        grasps="{grasps}" support_height="{support_height}"/>
      <ClearGraspFailures name="ClearFailures" failures="{failures}"/>
    </Sequence>
  </BehaviorTree>
</root>
