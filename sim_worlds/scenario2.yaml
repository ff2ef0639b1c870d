# scenario2: Thesis scenario 2: a larger room; the robot starts far from the table, facing away from it.
# Schema: docs/simulator.md. Units: metres, radians, kg. Walls: 0.1 m thick, 1.2 m high unless given.
name: scenario2
description: "Thesis scenario 2: a larger room; the robot starts far from the table, facing away from it."
rooms:
  - {name: room, min: [0, 0], max: [8, 6]}
walls:
  - {from: [0, 0], to: [8, 0]}
  - {from: [8, 0], to: [8, 6]}
  - {from: [8, 6], to: [0, 6]}
  - {from: [0, 6], to: [0, 0]}
tables:
  - name: table
    center: [5.8, 3.8]
    yaw: 0.0
    size: [0.8, 0.6]
    height: 0.5
  - name: side_table
    center: [7.45, 1.0]
    size: [0.5, 0.5]
    height: 0.45
  - name: cabinet
    center: [0.5, 5.45]
    size: [0.8, 0.5]
    height: 0.8
    color: [0.75, 0.75, 0.78, 1]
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
  start: [2.2, 1.8, 3.14159]  # x, y, yaw of base_footprint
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
