<?xml version="1.0" encoding="UTF-8"?>
<!-- Fetch an object: explore until it is seen, then approach and grasp it, with retries. -->
<root BTCPP_format="4" main_tree_to_execute="Fetch">
  <BehaviorTree ID="Fetch">
    <Sequence name="fetch">
      <SetBlackboard value="apple" output_key="{target}"/>
      <Timeout msec="300000">
        <ReactiveFallback name="find">
          <IsDetected label="{target}"/>
          <Parallel success_count="1" failure_count="1">
            <Explore target_label="{target}" min_score="0.6" target_pose="{object_pose}"/>
            <KeepRunningUntilFailure>
              <LookAround/>
            </KeepRunningUntilFailure>
          </Parallel>
        </ReactiveFallback>
      </Timeout>
      <RetryUntilSuccessful num_attempts="3">
        <SubTree ID="ApproachAndGrasp" name="grasp" pose="{object_pose}"/>
      </RetryUntilSuccessful>
      <Delay delay_msec="500">
        <ForceSuccess>
          <Lift height="0.08"/>
        </ForceSuccess>
      </Delay>
    </Sequence>
  </BehaviorTree>

  <BehaviorTree ID="ApproachAndGrasp">
    <RecoveryNode number_of_retries="2">
      <SequenceWithMemory>
        <Approach goal="{pose}" tolerance="{tolerance}"/>
        <GraspObject target_pose="{pose}" grasp="{grasp}"/>
      </SequenceWithMemory>
      <Inverter>
        <AlwaysFailure/>
      </Inverter>
    </RecoveryNode>
  </BehaviorTree>

  <TreeNodesModel>
    <SubTree ID="ApproachAndGrasp">
      <input_port name="pose">where the object is</input_port>
      <input_port name="tolerance" default="0.05">how close the base must get, in metres</input_port>
      <output_port name="grasp">the grasp executed</output_port>
    </SubTree>
  </TreeNodesModel>
</root>
