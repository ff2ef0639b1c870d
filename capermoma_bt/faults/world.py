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
                p.changeDynamics(robot.body, link, lateralFriction=info[1] * factor,
                                 spinningFriction=info[7] * factor, physicsClientId=client)
        self.count += 1
        self.record(f"finger friction x{factor:g}")


#: Directions tried for a push, counted from the seeded one (a free spot on the table is needed).
_PUSH_DIRECTIONS = 16
#: The target must stay this far from every other object's centre after the push (m): no overlap.
_CLEARANCE = 0.10


class TargetNudge(Fault):
    """``target_nudge``: once, while the base drives toward the target and is between ``near`` and a
    seeded distance in [``near``, ``far``] from it, the target is moved ``dist`` metres across its
    table in a seeded direction (the first of 16 that keeps it on the table and clear of the others)."""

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
        others = [b for b in session.world.built.objects.values() if b != body]
        centres = [np.asarray(p.getBasePositionAndOrientation(b, physicsClientId=client)[0][:2]) for b in others]
        dist = float(self.p["dist"])
        for k in range(_PUSH_DIRECTIONS):
            a = self.heading + 2.0 * math.pi * k / _PUSH_DIRECTIONS
            new = np.array([pos[0] + dist * math.cos(a), pos[1] + dist * math.sin(a), pos[2] + 0.001])
            if any(np.linalg.norm(new[:2] - c) < _CLEARANCE for c in centres):
                continue
            if not _supported(client, new, body):
                continue
            p.resetBasePositionAndOrientation(body, new.tolist(), list(orn), physicsClientId=client)
            p.resetBaseVelocity(body, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], physicsClientId=client)
            self.count += 1
            self.record(f"target pushed {dist * 100:.1f} cm toward {math.degrees(a) % 360:.0f} deg with the base "
                        f"{d:.2f} m away")
            return
        self.record("no free spot on the table for the push: the target stayed")


def _supported(client: int, at: np.ndarray, body: int, margin: float = 0.06) -> bool:
    """Whether the surface under ``at`` and around it (``margin``) is the one the target stands on."""
    aabb_lo, aabb_hi = p.getAABB(body, physicsClientId=client)
    bottom = float(aabb_lo[2])
    height = float(aabb_hi[2]) - bottom
    z_from, z_to = at[2] + 0.5 * height, at[2] - height - 0.05
    support = None
    for dx, dy in ((0.0, 0.0), (margin, 0.0), (-margin, 0.0), (0.0, margin), (0.0, -margin)):
        hits = p.rayTestBatch([[at[0] + dx, at[1] + dy, z_from]], [[at[0] + dx, at[1] + dy, z_to]],
                              physicsClientId=client)
        hit = hits[0]
        if hit[0] == body:  # the ray met the target itself at its old place: look below it
            hits = p.rayTestBatch([[at[0] + dx, at[1] + dy, bottom - 0.002]], [[at[0] + dx, at[1] + dy, z_to]],
                                  physicsClientId=client)
            hit = hits[0]
        if hit[0] < 0:
            return False
        if support is None:
            support = hit[0]
        elif hit[0] != support:
            return False
    return True
