<root BTCPP_format="4" main_tree_to_execute="Pick">
  <BehaviorTree ID="Pick">
    <Sequence name="pick">
      <Explor target_label="apple"/>
      <Explore min_scor="0.7" target_pose="{pose}"/>
      <Explore target_label="cup" min_score="high"/>
      <Inverter/>
      <ForceSuccess>
        <AlwaysSuccess/>
        <AlwaysFailure/>
      </ForceSuccess>
      <LookAround><AlwaysSuccess/></LookAround>
      <RecoveryNode><AlwaysSuccess/></RecoveryNode>
      <Approach goal="{goal_pose}" tolerance="{tol}"/>
      <Lift height="0.1" _skipIf="done"/>
      <Explore target_label="x" target_pose="pose"/>
      <Parallel success_count="3"><AlwaysSuccess/><AlwaysSuccess/></Parallel>
      <SubTree ID="Grasp" objct="{pose}"/>
      <SubTree ID="Graps"/>
      <SubTree ID="Loop"/>
      <GraspObject target_pose="{pose}" grasp="{tol}"/>
    </Sequence>
  </BehaviorTree>
  <BehaviorTree ID="Grasp">
    <GraspObject target_pose="{object}"/>
  </BehaviorTree>
  <BehaviorTree ID="Loop">
    <SubTree ID="Loop2"/>
  </BehaviorTree>
  <BehaviorTree ID="Loop2">
    <SubTree ID="Loop"/>
  </BehaviorTree>
  <BehaviorTree ID="Empty"/>
</root>
