"""Shared fixtures: small test worlds written to tmp_path."""

from __future__ import annotations

import pytest

#: A 4 x 4 m room; a table whose front edge is 0.55 m ahead of the robot; the apple on it where
#: the arm held forward (arm_flex -pi/2) puts the open hand around it; a wall 1.5 m behind... see
#: the tests for the numbers.
GRASP_WORLD = """\
name: grasp_test
walls:
  - {from: [-2, -2], to: [2.5, -2]}
  - {from: [2.5, -2], to: [2.5, 2]}
  - {from: [2.5, 2], to: [-2, 2]}
  - {from: [-2, 2], to: [-2, -2]}
tables:
  - {name: table, center: [0.85, 0.0], size: [0.6, 0.6], height: 0.40}
target:
  kind: apple
  on: table
  poses:
    - [-0.148, 0.078]
objects:
  - {kind: grey_can, on: table, at: [0.15, -0.2]}
  - {kind: green_ball, at: [-1.0, 1.0]}
robot:
  start: [0.0, 0.0, 0.0]
  joints: {arm_flex_joint: -1.5708, wrist_flex_joint: 0.0, arm_roll_joint: 0.0, arm_lift_joint: 0.25}
"""

#: An empty 4 x 3 m room with a table in a corner, for driving, sensors and walls.
ROOM_WORLD = """\
name: room_test
walls:
  - {from: [0, 0], to: [4, 0]}
  - {from: [4, 0], to: [4, 3]}
  - {from: [4, 3], to: [0, 3]}
  - from: [0, 3]
    to: [0, 0]
    doorways: [{at: 1.5, width: 1.0}]
tables:
  - {name: table, center: [3.5, 2.5], size: [0.6, 0.6], height: 0.5}
target:
  kind: apple
  on: table
  poses:
    - [0.0, 0.0]
    - [0.1, -0.1]
robot:
  start: [1.0, 1.5, 0.0]
randomize:
  start_xy: 0.2
  start_yaw: 0.3
  target_xy: 0.05
"""


@pytest.fixture
def grasp_world(tmp_path):
    path = tmp_path / "grasp_test.yaml"
    path.write_text(GRASP_WORLD)
    return path


@pytest.fixture
def room_world(tmp_path):
    path = tmp_path / "room_test.yaml"
    path.write_text(ROOM_WORLD)
    return path
