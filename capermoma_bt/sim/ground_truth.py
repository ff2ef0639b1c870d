"""Ground truth: what really happened in the simulation, for the metrics (never for skills)."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from capermoma_bt.sim.world_build import BuiltWorld


@dataclass(eq=False)
class GroundTruth:
    """What really happened in the simulation, for metrics (never for skills).

    Attributes:
        p: the PyBullet module (the world's client is ``built.client``).
        built: the world as built.
        robot_body: the robot's body id.
        finger_links: the robot's link indices that count as "between the fingers" (one tuple per finger).
        base_contact_events: returns the robot's base contacts as (sim time, body id) episodes.
        true_base_pose: returns the robot's true base pose (a
            :class:`~capermoma_bt.robot.interface.Pose2D`, from the virtual joints); see :meth:`base_pose`.
        start_poses: the objects' poses at the start (:meth:`record_start`, first when created).
    """

    p: Any
    built: BuiltWorld
    robot_body: int
    finger_links: tuple[Sequence[int], Sequence[int]]
    base_contact_events: Callable[[], Sequence[tuple[float, int]]]
    true_base_pose: Callable[[], Any] | None = None
    start_poses: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict, init=False)

    def __post_init__(self) -> None:
        self.record_start()

    def record_start(self) -> None:
        """Take the objects' current poses as their start (after they settled on their tables)."""
        cid = self.built.client
        for name, body in self.built.objects.items():
            pos, quat = self.p.getBasePositionAndOrientation(body, physicsClientId=cid)
            self.start_poses[name] = (np.array(pos), np.array(quat))

    @property
    def target_name(self) -> str:
        return self.built.resolved.target.spec.name

    @property
    def target_body(self) -> int:
        return self.built.target_body

    @property
    def target_label(self) -> str:
        return self.built.resolved.target.spec.kind.label

    def target_start_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """(position, quaternion xyzw) of the target when the world was built."""
        return self.start_poses[self.target_name]

    def pose(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        pos, quat = self.p.getBasePositionAndOrientation(self.built.objects[name], physicsClientId=self.built.client)
        return np.array(pos), np.array(quat)

    def fingers_touching(self, body: int) -> tuple[bool, bool]:
        """Whether the left and the right finger touch ``body``."""
        out = []
        for links in self.finger_links:
            touching = False
            for link in links:
                if self.p.getContactPoints(self.robot_body, body, link, -1, physicsClientId=self.built.client):
                    touching = True
                    break
            out.append(touching)
        return out[0], out[1]

    def lifted(self, min_height: float = 0.05) -> bool:
        """The target is >= ``min_height`` above its start and in contact with both fingers."""
        pos, _ = self.pose(self.target_name)
        if float(pos[2]) < float(self.start_poses[self.target_name][0][2]) + min_height:
            return False
        return all(self.fingers_touching(self.target_body))

    def base_pose(self) -> Any:
        """The robot's true base pose (:class:`~capermoma_bt.robot.interface.Pose2D`)."""
        if self.true_base_pose is None:
            raise RuntimeError("this GroundTruth was built without the robot's base pose; use open_session()")
        return self.true_base_pose()

    def base_contacts(self) -> list[tuple[float, str]]:
        """Every contact episode of the base: (sim time, label of what it touched)."""
        return [(t, self.built.labels.get(b, f"body{b}")) for t, b in self.base_contact_events()]

    def base_table_contacts(self) -> int:
        """How many times the base ran into a table."""
        tables = set(self.built.tables.values())
        return sum(1 for _, b in self.base_contact_events() if b in tables)

    def displacement(self, name: str) -> float:
        """How far an object's centre moved since the start (m)."""
        return float(np.linalg.norm(self.pose(name)[0] - self.start_poses[name][0]))

    def displacements(self) -> dict[str, float]:
        return {n: self.displacement(n) for n in self.built.objects}

    def tilt(self, name: str) -> float:
        """Angle (rad) between the object's up axis now and at the start."""
        p = self.p
        up0 = np.array(p.getMatrixFromQuaternion(self.start_poses[name][1])).reshape(3, 3)[:, 2]
        up = np.array(p.getMatrixFromQuaternion(self.pose(name)[1])).reshape(3, 3)[:, 2]
        return float(math.acos(max(-1.0, min(1.0, float(up0 @ up)))))

    def knocked_over(self, name: str) -> bool:
        """Tilted more than 45 degrees (never for spheres, which have no up)."""
        kind = self.built.kinds[self.built.objects[name]]
        return bool(kind.shape != "sphere" and self.tilt(name) > math.radians(45.0))

    def fell_to_floor(self, name: str) -> bool:
        body = self.built.objects[name]
        return bool(self.p.getContactPoints(body, self.built.floor, physicsClientId=self.built.client)) and bool(
            self.start_poses[name][0][2] > 0.2
        )

    def summary(self) -> dict[str, Any]:
        """A dict for logs: lifted, contacts, and per object displacement / knocked over / fell."""
        return {
            "target": self.target_name,
            "lifted": self.lifted(),
            "base_table_contacts": self.base_table_contacts(),
            "objects": {
                n: {
                    "moved_m": round(self.displacement(n), 4),
                    "knocked_over": self.knocked_over(n),
                    "fell_to_floor": self.fell_to_floor(n),
                }
                for n in self.built.objects
            },
        }
