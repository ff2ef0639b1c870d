# Blackboard mistakes: a key nobody writes, a remapping to a key that is not used, a type mismatch.
main_tree: Main
trees:
  Main:
    root:
      Sequence:
        - Explore: {target_label: "{target}", target_pose: "{pose}"}
        - SubTree: {ID: Grasp, object: "{pose}"}
        - Lift: {height: "{pose}"}
  Grasp:
    ports:
      target: {direction: input}
    root:
      GraspObject: {target_pose: "{target}"}
