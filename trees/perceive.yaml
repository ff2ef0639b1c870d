# capermoma_bt tree file; the format is described in docs/tree-files.md
main_tree: Perceive
trees:
  Perceive:
    root:
      Sequence:
        name: Perceive
        children:
          - Explore: {name: Explore, target_point: "{target_point}"}
          - SubTree:
              ID: ApproachAndMap
              name: ApproachAndMap
              target_point: "{target_point}"
              target_cloud: "{target_cloud}"
              scene_cloud: "{scene_cloud}"
              gaze_error_px: "{gaze_error_px}"
              surface_points: "{surface_points}"
  ApproachAndMap:
    root:
      Parallel:
        name: GazeApproachMap
        success_count: 2
        failure_count: 1
        children:
          - Gaze: {name: Gaze, target_point: "{target_point}", gaze_error_px: "{gaze_error_px}"}
          - Approach: {name: Approach, target_point: "{target_point}"}
          - MapObject:
              name: MapObject
              target_cloud: "{target_cloud}"
              scene_cloud: "{scene_cloud}"
              surface_points: "{surface_points}"
