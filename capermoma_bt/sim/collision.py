"""Whole-body collision checking in a second PyBullet client, so the running simulation is untouched.

The checker client holds a copy of the scene (walls, tables and the objects at the poses they had
when :meth:`SceneCollisionChecker.checker` was last called) and a kinematic copy of the robot
(never stepped: joints are set with ``resetJointState`` and only collision detection runs).
Self-collision is checked for all link pairs except parents/children and the pairs that touch in
(nearly) every configuration, which a sampling pass finds once per model (like MoveIt's
adjacency matrix).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence

import numpy as np
import pybullet as p

from capermoma_bt.robot import hsrb_model as hm
from capermoma_bt.sim import hsrb, sensors
from capermoma_bt.sim.world_build import body_indices

#: A configuration collides when some link penetrates deeper than this (m).
ROBOT_TOLERANCE = 0.001
#: The attached object may sink this deep into what it rests on (at the start of a lift).
ATTACHED_TOLERANCE = 0.005

_HAND_LINKS = (
    "hand_palm_link",
    "hand_motor_dummy_link",
    *hsrb.FINGER_LINKS,
    *hsrb.FINGER_TIP_FRAMES,
    "wrist_roll_link",
)


def _base_name(name: str) -> str:
    return name if name.endswith("_joint") else f"{name}_joint"


class SceneCollisionChecker:
    """Owns the checker client of one :class:`capermoma_bt.sim.robot.SimRobot`.

    Args:
        robot: the simulated robot (its current joints are the defaults of a check).
        copy_scene: creates the scene in a client; returns main body id -> copy body id.
        samples: random configurations used to find always-touching link pairs.
    """

    def __init__(self, robot, copy_scene: Callable[[int], Mapping[int, int]], samples: int = 150) -> None:
        self._robot = robot
        self.client = p.connect(p.DIRECT)
        self._map = dict(copy_scene(self.client))
        flags = p.URDF_USE_SELF_COLLISION | p.URDF_USE_SELF_COLLISION_EXCLUDE_ALL_PARENTS | p.URDF_USE_IMPLICIT_CYLINDER
        self.body = p.loadURDF(robot.urdf_path(), useFixedBase=True, flags=flags, physicsClientId=self.client)
        self._joint, self._link = body_indices(p, self.client, self.body)
        self._hand = {self._link[n] for n in _HAND_LINKS}
        fingers = [self._link[n] for n in hsrb.FINGER_LINKS]
        self.allowed_pairs: set[tuple[int, int]] = {(a, b) for a in fingers for b in fingers if a != b}
        self._find_always_touching(samples)

    # ------------------------------------------------------------------ set-up
    def _set(self, q: Mapping[str, float]) -> None:
        cid = self.client
        for name, value in q.items():
            if name in self._joint:
                p.resetJointState(self.body, self._joint[name], float(value), physicsClientId=cid)
        if "arm_lift_joint" in q:
            p.resetJointState(
                self.body,
                self._joint["torso_lift_joint"],
                hm.TORSO_RATIO * float(q["arm_lift_joint"]),
                physicsClientId=cid,
            )
        if "hand_motor_joint" in q:
            h = float(q["hand_motor_joint"])
            for side in ("l", "r"):
                p.resetJointState(self.body, self._joint[f"hand_{side}_proximal_joint"], h, physicsClientId=cid)
                p.resetJointState(self.body, self._joint[f"hand_{side}_distal_joint"], -h, physicsClientId=cid)

    def _self_pairs(self, tolerance: float) -> set[tuple[int, int]]:
        p.performCollisionDetection(physicsClientId=self.client)
        out = set()
        for c in p.getContactPoints(bodyA=self.body, bodyB=self.body, physicsClientId=self.client):
            if c[8] < -tolerance:
                out.add((min(c[3], c[4]), max(c[3], c[4])))
        return out

    def _find_always_touching(self, samples: int) -> None:
        # far away from the scene so that only self-contacts count
        rng = np.random.default_rng(12345)
        counts: dict[tuple[int, int], int] = {}
        movable = hm.ARM_JOINTS + hm.HEAD_JOINTS
        for _ in range(samples):
            q = {"odom_x_joint": 1000.0, "odom_y_joint": 1000.0, "odom_t_joint": 0.0}
            for n in movable:
                lo, hi = hm.joint_limits(n)
                q[n] = float(rng.uniform(lo, hi))
            q["hand_motor_joint"] = float(rng.uniform(0.0, 1.24))
            self._set(q)
            for pair in self._self_pairs(ROBOT_TOLERANCE):
                counts[pair] = counts.get(pair, 0) + 1
        for pair, hits in counts.items():
            if hits >= 0.95 * samples:
                self.allowed_pairs.add(pair)
                self.allowed_pairs.add((pair[1], pair[0]))
        self._set({"odom_x_joint": 0.0, "odom_y_joint": 0.0})

    def self_collisions(self) -> list[tuple[int, int]]:
        """The robot's own link pairs in collision at the configuration set last (allowed pairs left out)."""
        return sorted(pair for pair in self._self_pairs(ROBOT_TOLERANCE) if pair not in self.allowed_pairs)

    def sync_objects(self) -> None:
        """Copy the current poses of the scene's movable bodies from the simulation."""
        main = self._robot.client
        for src, dst in self._map.items():
            if p.getBodyInfo(src, physicsClientId=main) and p.getDynamicsInfo(src, -1, physicsClientId=main)[0] > 0:
                pos, quat = p.getBasePositionAndOrientation(src, physicsClientId=main)
                p.resetBasePositionAndOrientation(dst, pos, quat, physicsClientId=self.client)

    def checker(self, ignore_bodies: Sequence[int] = (), attached_body: int | None = None) -> CollisionCheck:
        """A callable ``q -> bool`` (True: free), for the scene as it is now."""
        self.sync_objects()
        defaults = {_base_name(k): v for k, v in self._robot.joint_positions().items()}
        ignore = {self._map[b] for b in ignore_bodies if b in self._map}
        attached = None
        if attached_body is not None:
            if attached_body not in self._map:
                raise ValueError(f"attached body {attached_body} is not an object of the scene")
            # the grasp itself is physical: palm and object both as they truly are (--sensing odometry)
            T_palm = self._robot.ground_truth_link_pose("hand_palm_link")
            pos, quat = p.getBasePositionAndOrientation(attached_body, physicsClientId=self._robot.client)
            T_obj = sensors.pose_matrix(pos, quat)
            attached = (self._map[attached_body], np.linalg.inv(T_palm) @ T_obj)
        return CollisionCheck(self, defaults, ignore, attached)

    def close(self) -> None:
        if self.client >= 0:
            try:
                p.disconnect(physicsClientId=self.client)
            except p.error:
                pass
            self.client = -1


class CollisionCheck:
    """``check(q) -> bool``: True when the configuration is free of collisions.

    ``q`` maps joint names (``arm_flex_joint`` ...; the base as ``odom_x``/``odom_y``/``odom_t``
    or with ``_joint``; ``hand_motor_joint`` optional) to values; missing joints keep the robot's
    values at the time the checker was made. ``last_contacts`` lists what collided last time.
    """

    def __init__(
        self,
        owner: SceneCollisionChecker,
        defaults: Mapping[str, float],
        ignore: set[int],
        attached: tuple[int, np.ndarray] | None,
    ) -> None:
        self._owner = owner
        self._defaults = dict(defaults)
        self._ignore = ignore
        self._attached = attached
        self.last_contacts: list[tuple[str, str]] = []

    def __call__(self, q: Mapping[str, float]) -> bool:
        o = self._owner
        cid, body = o.client, o.body
        full = dict(self._defaults)
        full.update({_base_name(k): float(v) for k, v in q.items()})
        o._set(full)
        att_body = None
        if self._attached is not None:
            att_body, T_rel = self._attached
            st = p.getLinkState(body, o._link["hand_palm_link"], computeForwardKinematics=True, physicsClientId=cid)
            T = sensors.pose_matrix(st[4], st[5]) @ T_rel
            quat = _quat_from_matrix(T[:3, :3])
            p.resetBasePositionAndOrientation(att_body, T[:3, 3].tolist(), quat, physicsClientId=cid)
        p.performCollisionDetection(physicsClientId=cid)
        hits: list[tuple[str, str]] = []
        for c in p.getContactPoints(bodyA=body, physicsClientId=cid):
            other, la, lb, dist = c[2], c[3], c[4], c[8]
            if other == body:
                if (la, lb) in o.allowed_pairs or dist >= -ROBOT_TOLERANCE:
                    continue
                hits.append((f"link {la}", f"link {lb}"))
            elif other in self._ignore:
                continue
            elif other == att_body:
                if la in o._hand or dist >= -ROBOT_TOLERANCE:
                    continue
                hits.append((f"link {la}", "attached object"))
            elif dist < -ROBOT_TOLERANCE:
                hits.append((f"link {la}", f"body {other}"))
        if att_body is not None:
            for c in p.getContactPoints(bodyA=att_body, physicsClientId=cid):
                other, dist = c[2], c[8]
                if other in (body, att_body) or other in self._ignore:
                    continue
                if dist < -ATTACHED_TOLERANCE:
                    hits.append(("attached object", f"body {other}"))
        self.last_contacts = hits
        return not hits


def _quat_from_matrix(R: np.ndarray) -> list[float]:
    """Quaternion (x, y, z, w) of a rotation matrix."""
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    if tr > 0.0:
        s = math.sqrt(tr + 1.0) * 2.0
        return [(R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s, 0.25 * s]
    i = int(np.argmax([R[0, 0], R[1, 1], R[2, 2]]))
    if i == 0:
        s = math.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2]) * 2.0
        return [0.25 * s, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s, (R[2, 1] - R[1, 2]) / s]
    if i == 1:
        s = math.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2]) * 2.0
        return [(R[0, 1] + R[1, 0]) / s, 0.25 * s, (R[1, 2] + R[2, 1]) / s, (R[0, 2] - R[2, 0]) / s]
    s = math.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1]) * 2.0
    return [(R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, 0.25 * s, (R[1, 0] - R[0, 1]) / s]
