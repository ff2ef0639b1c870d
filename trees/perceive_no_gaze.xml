<?xml version="1.0" encoding="UTF-8"?>
<!-- The first half of the pipeline (thesis §4.2.1-4.2.6): explore the unknown room until the target is
     seen, then approach and map it with the head moving by image entropy instead of gazing (thesis Experiment 2a).
     Run it with capermoma run, world scenario2, on the simulator (see the README). -->
<root BTCPP_format="4" main_tree_to_execute="Perceive">
  <BehaviorTree ID="Perceive">
    <Sequence name="Perceive">
      <Explore name="Explore" target_point="{target_point}"/>
      <SubTree ID="ApproachAndMap" name="ApproachAndMap" target_point="{target_point}"
               target_cloud="{target_cloud}" scene_cloud="{scene_cloud}"
               surface_points="{surface_points}"/>
    </Sequence>
  </BehaviorTree>

  <!-- LookAround never succeeds: the Parallel ends when Approach and MapObject have both succeeded. -->
  <BehaviorTree ID="ApproachAndMap">
    <Parallel name="GazeApproachMap" success_count="2" failure_count="1">
      <LookAround name="NoGaze"/>
      <Approach name="Approach" target_point="{target_point}" face_target="false"/>
      <MapObject name="MapObject" target_cloud="{target_cloud}" scene_cloud="{scene_cloud}"
                 surface_points="{surface_points}"/>
    </Parallel>
  </BehaviorTree>
</root>
