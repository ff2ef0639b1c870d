# scenario3: Thesis scenario 3: the robot starts in a separate room and must pass a doorway to find the table.
# Schema: docs/simulator.md. Units: metres, radians, kg. Walls: 0.1 m thick, 1.2 m high unless given.
name: scenario3
description: "Thesis scenario 3: the robot starts in a separate room and must pass a doorway to find the table."
rooms:
  - {name: table room, min: [0, 0], max: [6, 5]}
  - {name: start room, min: [6, 0], max: [10, 5]}
walls:
  - {from: [0, 0], to: [10, 0]}
  - {from: [10, 0], to: [10, 5]}
  - {from: [10, 5], to: [0, 5]}
  - {from: [0, 5], to: [0, 0]}
  - from: [6, 0]
    to: [6, 5]
    doorways: [{at: 1.5, width: 1.0}]
tables:
  - name: table
    center: [2.5, 3.2]
    yaw: 0.0
    size: [0.8, 0.6]
    height: 0.5
  - name: side_table
    center: [0.45, 0.8]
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
robot:
  start: [8.5, 3.5, 0.0]  # x, y, yaw of base_footprint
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
