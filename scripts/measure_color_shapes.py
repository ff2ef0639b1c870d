#!/usr/bin/env python3
"""Shape features of red blobs in the simulator's head camera: the apple against scenario 4's red decoy.

The colour detector tells the apple from the red decoy cube by circle fill (pixel count over the area
of the minimum enclosing circle). This script places the robot (teleported: a measurement, not a
trial) at 1.0-2.5 m from each object, from six directions, points the head at it with the model's
kinematics, and prints the blob's pixel count, circle fill, circularity and solidity. It set the
apple's ``circle_fill_min`` in capermoma_bt/perception/color.py.

    .venv/bin/python scripts/measure_color_shapes.py
"""

from __future__ import annotations

import math

import cv2
import numpy as np
import pybullet as p

from capermoma_bt.perception.color import ColorDetector
from capermoma_bt.planning.head import solve_head
from capermoma_bt.robot.interface import Pose2D
from capermoma_bt.sim.session import open_session


def measure(world: str, obj: str) -> None:
    with open_session(world, pose=0, seed=0) as s:
        robot, gt = s.robot, s.world.ground_truth
        pos, _ = gt.pose(obj)
        loose = {"apple": {"circle_fill_min": 0.0, "circularity_min": 0.0, "solidity_min": 0.0, "aspect_max": 10}}
        det = ColorDetector(labels=["apple"], color_table=loose)
        for dist in (1.0, 1.5, 2.0, 2.5):
            for ang in np.arange(6.0):
                x, y, heading = pos[0] + dist * math.cos(ang), pos[1] + dist * math.sin(ang), ang + math.pi
                for joint, value in (("odom_x_joint", x), ("odom_y_joint", y), ("odom_t_joint", heading)):
                    p.resetJointState(robot.body, robot.joint_index(joint), value, physicsClientId=s.client)
                pan, tilt = solve_head(pos, Pose2D(x, y, heading), 0.0, None)
                for joint, value in (("head_pan_joint", pan), ("head_tilt_joint", tilt)):
                    p.resetJointState(robot.body, robot.joint_index(joint), value, physicsClientId=s.client)
                s.step(1.0 / 240.0)  # a new stamp, so the camera renders again
                frame = robot.camera_frame()
                hsv = cv2.cvtColor(np.ascontiguousarray(frame.rgb), cv2.COLOR_RGB2HSV)
                binary = det.label_mask(hsv, "apple")
                contours, _ = cv2.findContours(binary, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
                for c in contours:
                    area = cv2.contourArea(c)
                    if area < 20:
                        continue
                    (_, _), radius = cv2.minEnclosingCircle(c)
                    roi = np.zeros(binary.shape, np.uint8)
                    cv2.drawContours(roi, [c], -1, 1, cv2.FILLED)
                    pixels = int(roi.sum())
                    fill = pixels / (math.pi * (radius + 0.5) ** 2)
                    circ = 4 * math.pi * area / cv2.arcLength(c, True) ** 2
                    sol = area / cv2.contourArea(cv2.convexHull(c))
                    print(
                        f"{obj:12s} {dist:.1f} m  dir {ang:.0f} rad  {pixels:4d} px  fill {fill:.2f}  "
                        f"circularity {circ:.2f}  solidity {sol:.2f}"
                    )


if __name__ == "__main__":
    for name in ("red_block_1", "apple"):
        measure("scenario4", name)
