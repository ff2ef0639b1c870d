"""Faults in the simulated world: a slippery grasp and a target that is pushed while the robot comes.

These act on the simulator itself (PyBullet), where such faults arise on a real robot: in the
contact between the pads and the object, and in the object's pose. The robot only sees their effects.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pybullet as p

from capermoma_bt.faults.base import Fault


class GripFriction(Fault):
    """``grip_friction``: the finger links' lateral and spinning friction times ``factor``."""

    def install(self, session: Any) -> None:
        robot = session.robot
        client = robot.client
        factor = float(self.p["factor"])
        for finger in robot.finger_links:
            for link in finger:
                info = p.getDynamicsInfo(robot.body, link, physicsClientId=client)
                p.changeDynamics(
                    robot.body,
                    link,
                    lateralFriction=info[1] * factor,
                    spinningFriction=info[7] * factor,
                    physicsClientId=client,
                )
        self.count += 1
        self.record(f"finger friction x{factor:g}")


#: Directions tried for a push, counted from the seeded one (a free spot on the table is needed).
_PUSH_DIRECTIONS = 16
#: The gap the target keeps to every other object after the push (m; sizes from their bounding boxes).
_CLEARANCE = 0.01


class TargetNudge(Fault):
    """``target_nudge``: once, while the base drives toward the target and is between ``near`` and a
    seeded distance in [``near``, ``far``] from it, the target is moved ``dist`` metres across its
    table in a seeded direction (the first of 16 that keeps it on its table and clear of the other objects)."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.trigger_m = float(self.rng.uniform(float(self.p["near"]), float(self.p["far"])))
        self.heading = float(self.rng.uniform(0.0, 2.0 * math.pi))
        self._prev: float | None = None
        self.done = False

    def after_step(self, session: Any, now: float) -> None:
        if self.done:
            return
        gt = session.world.ground_truth
        body = gt.target_body
        if any(gt.fingers_touching(body)):
            return
        pos, orn = gt.pose(gt.target_name)
        base = session.robot.base_pose()
        d = math.hypot(pos[0] - base.x, pos[1] - base.y)
        prev, self._prev = self._prev, d
        if prev is None or not (d < prev - 1e-4 and float(self.p["near"]) < d <= self.trigger_m):
            return
        self.done = True
        client = session.client
        table = _table_under(session, np.asarray(pos[:2], float))
        if table is None:
            self.record("the target stands on no table: it stayed")
            return
        lo, hi = p.getAABB(body, physicsClientId=client)
        margin = 0.5 * max(hi[0] - lo[0], hi[1] - lo[1]) + 0.02  # the whole object stays on the top
        radius = margin - 0.02
        others = []  # (centre, how near the target's centre may come) of every other object
        for other in session.world.built.objects.values():
            if other != body:
                olo, ohi = p.getAABB(other, physicsClientId=client)
                centre = np.asarray(p.getBasePositionAndOrientation(other, physicsClientId=client)[0][:2])
                others.append((centre, radius + 0.5 * max(ohi[0] - olo[0], ohi[1] - olo[1]) + _CLEARANCE))
        dist = float(self.p["dist"])
        for k in range(_PUSH_DIRECTIONS):
            a = self.heading + 2.0 * math.pi * k / _PUSH_DIRECTIONS
            new = np.array([pos[0] + dist * math.cos(a), pos[1] + dist * math.sin(a), pos[2] + 0.001])
            if any(np.linalg.norm(new[:2] - c) < keep for c, keep in others):
                continue
            if not _on_table(session, new[:2], table["name"], margin):
                continue
            p.resetBasePositionAndOrientation(body, new.tolist(), list(orn), physicsClientId=client)
            p.resetBaseVelocity(body, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], physicsClientId=client)
            self.count += 1
            self.record(
                f"target pushed {dist * 100:.1f} cm toward {math.degrees(a) % 360:.0f} deg with the base {d:.2f} m away"
            )
            return
        self.record("no free spot on the table for the push: the target stayed")


def _table_under(session: Any, xy: np.ndarray) -> dict | None:
    """The table whose top holds point ``xy`` (its pose from the simulator, its size from the world)."""
    client = session.client
    for table in session.world.table_info():
        centre, quat = p.getBasePositionAndOrientation(table["body"], physicsClientId=client)
        yaw = p.getEulerFromQuaternion(quat)[2]
        c, s = math.cos(-yaw), math.sin(-yaw)
        dx, dy = xy[0] - centre[0], xy[1] - centre[1]
        local = np.array([c * dx - s * dy, s * dx + c * dy])
        half = np.asarray(table["size"], float)[:2] / 2.0
        if np.all(np.abs(local) <= half):
            return {"name": table["name"], "local": local, "half": half}
    return None


def _on_table(session: Any, xy: np.ndarray, table: str, margin: float) -> bool:
    """Whether ``xy`` lies on table ``table`` at least ``margin`` inside its edges."""
    under = _table_under(session, xy)
    return (
        under is not None and under["name"] == table and bool(np.all(np.abs(under["local"]) <= under["half"] - margin))
    )
