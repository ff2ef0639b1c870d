<?xml version="1.0" encoding="UTF-8"?>
<!-- PlaceObject: carry the held object to the run's place target (params["place_target"]), put it down
     upright, open, retreat, stow, and check with the camera that it rests in the region.
     Ports: grasp (GraspObject's held_grasp), support_height (SynthesizeGrasps'), placed_at (out).
     Each step is a skill, so the live view and the tick log show where the put-down is. The base pose
     is chosen by cause: a drive that fails (drive_failed) or an arm that cannot reach the place pose
     from where the base stands (place_motion) gives way to the next ranked base pose; any other failure
     (dropped, place_unreachable, ...) ends the put-down. Include it (<include path="place.xml"/>) and
     run it with <SubTree ID="PlaceObject" grasp="{held_grasp}" support_height="{support_height}"/>.
     Alone it needs its two inputs from outside: validate it with the options external-key grasp and
     external-key support_height of capermoma tree validate. -->
<root BTCPP_format="4">
  <BehaviorTree ID="PlaceObject">
    <Timeout name="PlaceBudget" msec="120000">
      <Sequence name="Place">
        <ChooseCarryStop name="ChooseCarryStop" approach_distance="{approach_distance}" near_point="{near_point}" stop="{stop}"
                         drive_seed="{drive_seed}" held_body="{held_body}"/>
        <FoldForCarry name="CarryPose" held_body="{held_body}"/>
        <DriveNearPlace name="GoNear" stop="{stop}" near_point="{near_point}" drive_seed="{drive_seed}"/>
        <PlanPlaceBase name="PlanBase" grasp="{grasp}" support_height="{support_height}" placements="{placements}"/>
        <NextPlacement name="FirstPlacement" placements="{placements}" placement="{placement}"/>
        <RecoveryNode name="NextBaseByCause" number_of_retries="10">
          <Sequence name="FromThisBase">
            <CarryToPlacement name="Drive" placement="{placement}" failure="{failure}" reason="{reason}"/>
            <PlanPutDown name="PlanArm" placement="{placement}" held_body="{held_body}"
                         preplace_path="{preplace_path}" descend_path="{descend_path}" failure="{failure}"
                         reason="{reason}"/>
          </Sequence>
          <Sequence name="NextBase">
            <FailureIs name="WrongBase" failure="{failure}" one_of="drive_failed,place_motion"/>
            <NextPlacement name="NextPlacement" placements="{placements}" reason="{reason}"
                           placement="{placement}"/>
          </Sequence>
        </RecoveryNode>
        <MoveToPrePlace name="PrePlace" path="{preplace_path}"/>
        <PutDown name="Descend" path="{descend_path}" speed="{descend_speed}"/>
        <Release name="Release" grasp="{grasp}" released_at="{released_at}"/>
        <RetreatFromPlace name="Retreat"/>
        <StowAfterPlace name="Stow"/>
        <VerifyPlaced name="Verify" released_at="{released_at}" placed_at="{placed_at}"/>
      </Sequence>
    </Timeout>
  </BehaviorTree>

  <TreeNodesModel>
    <SubTree ID="PlaceObject">
      <input_port name="grasp">the grasp the object is held with (GraspObject's held_grasp)</input_port>
      <input_port name="support_height">height of the surface it was picked from (m)</input_port>
      <input_port name="approach_distance" default="0.9">first stop this far from the region, m</input_port>
      <input_port name="descend_speed" default="0.2">put-down speed as a fraction of the limits</input_port>
      <output_port name="placed_at">where the camera saw the object after retreating (x, y, z)</output_port>
    </SubTree>
  </TreeNodesModel>
</root>
