# scenario4: Thesis scenario 4: the robot starts far away in a separate room; on the way stands a decoy table (same kind of table, no target, a red decoy block).
# Schema: docs/simulator.md. Units: metres, radians, kg. Walls: 0.1 m thick, 1.2 m high unless given.
name: scenario4
description: "Thesis scenario 4: the robot starts far away in a separate room; on the way stands a decoy table (same kind of table, no target, a red decoy block)."
rooms:
  - {name: table room, min: [0, 0], max: [4.5, 6]}
  - {name: decoy room, min: [4.5, 0], max: [8.5, 6]}
  - {name: start room, min: [8.5, 0], max: [12, 6]}
walls:
  - {from: [0, 0], to: [12, 0]}
  - {from: [12, 0], to: [12, 6]}
  - {from: [12, 6], to: [0, 6]}
  - {from: [0, 6], to: [0, 0]}
  - from: [4.5, 0]
    to: [4.5, 6]
    doorways: [{at: 5.0, width: 1.0}]
  - from: [8.5, 0]
    to: [8.5, 6]
    doorways: [{at: 1.1, width: 1.0}]
tables:
  - name: table
    center: [1.8, 2.5]
    yaw: 0.0
    size: [0.8, 0.6]
    height: 0.5
  - name: decoy_table
    center: [6.5, 3.8]
    size: [0.8, 0.6]
    height: 0.5
  - name: side_table
    center: [0.45, 5.3]
    size: [0.5, 0.5]
    height: 0.45
target:
  kind: apple
  on: table
  # thesis Fig. 5.2: five places on the table among the other objects; (x, y) in the table's frame
  # (origin at the top's centre, x along its 0.8 m side). --pose K picks poses[K] (thesis pose K+1).
  poses:
    - [-0.25, -0.17]
    - [0.00, 0.18]
    - [0.25, -0.05]
    - [-0.08, 0.02]
    - [0.28, 0.20]
objects:
  - {kind: green_box, on: table, at: [-0.27, 0.16], yaw: 0.3}
  - {kind: white_cup, on: table, at: [0.12, -0.17]}
  - {kind: grey_can, on: table, at: [0.14, 0.10]}
  - {kind: orange_box, on: table, at: [-0.22, -0.02], yaw: 0.5}
  - {kind: green_ball, on: table, at: [0.02, -0.12]}
  # the decoy table: same kind of table, no target; a red block to tempt a colour-only detector
  - {kind: red_block, role: decoy, on: decoy_table, at: [0.05, 0.05], yaw: 0.4}
  - {kind: green_box, on: decoy_table, at: [-0.25, -0.12]}
  - {kind: white_bowl, on: decoy_table, at: [0.22, -0.10]}
robot:
  start: [10.8, 4.5, 0.0]  # x, y, yaw of base_footprint
place_target:
  on: side_table
  center: [0.0, 0.0]
  size: [0.3, 0.3]
randomize:
  start_xy: 0.15
  start_yaw: 0.2
  object_xy: 0.015
  object_yaw: 0.5
  target_xy: 0.01
  shuffle_distractors: true
