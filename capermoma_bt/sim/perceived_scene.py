"""The robot's own collision scene (``--sensing perceived_scene``): what arm plans are checked against.

Without the step, :class:`~capermoma_bt.sim.collision.SceneCollisionChecker` checks configurations
against a copy of the true world. With it, :class:`PerceivedScene` checks them against what the robot
has sensed (docs/robot.md, "Sensing"):

- its hand (``wrist_roll_link``, ``hand_*``) and what it holds against the head camera's occupancy
  voxel map (:class:`~capermoma_bt.mapping.voxel_scene.VoxelScene`, fed every camera frame the robot
  takes, at most every 2 cm / 2 deg of camera motion or 0.5 s): occupied *and unknown* voxels block,
  so the hand moves only through space the head has seen free;
- the rest of its arm, its torso and head against the voxels seen occupied (the space beside its own
  body is rarely in view);
- its base's footprint against the occupied cells of its own laser map (an
  :class:`~capermoma_bt.mapping.occupancy.OccupancyGrid` of every scan it takes);
- self-collision with the robot's own model, as before.

The robot's body is sampled from its URDF's collision primitives (boxes and cylinders, points every
1.5 cm on their surfaces) and posed with the checker client's kinematics (the robot's own model, not
the world). The held object is the robot's own reconstruction of it: the target's TSDF cloud, in the
palm frame of the grasp it executed (``AttachedCloud``, from the skills). The checker client's copy of
the true world is never read here; it stays for the ideal path and the metrics.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence

import numpy as np
import pybullet as p

from capermoma_bt.mapping.occupancy import OccupancyGrid
from capermoma_bt.mapping.voxel_scene import FREE, OCCUPIED, VoxelScene
from capermoma_bt.robot import hsrb_model as hm
from capermoma_bt.robot.interface import AttachedCloud, CameraFrame, LaserScan
from capermoma_bt.sim import sensors
from capermoma_bt.sim.collision import SceneCollisionChecker

#: Surface sample spacing of the robot's collision primitives (m).
BODY_SPACING = 0.015
#: A camera frame joins the voxel map after this much camera motion (m, rad) or this much sim time (s).
FRAME_MOTION_M, FRAME_MOTION_RAD, FRAME_PERIOD_S = 0.02, math.radians(2.0), 0.5
#: A laser scan joins the base's map after this much base motion (m) or sim time (s).
SCAN_MOTION_M, SCAN_PERIOD_S = 0.05, 0.25
#: The laser map's cell (m).
LASER_CELL = 0.025
#: The links that may move only through space seen free (unknown blocks them): the hand and the wrist.
_HAND_PREFIXES = ("wrist_roll", "hand_")


def _box_points(half: np.ndarray, spacing: float) -> np.ndarray:
    axes = [np.linspace(-h, h, max(2, int(math.ceil(2 * h / spacing)) + 1)) for h in half]
    out = []
    for k in range(3):
        a, b = [axes[i] for i in range(3) if i != k]
        A, B = np.meshgrid(a, b, indexing="ij")
        for sign in (-1.0, 1.0):
            face = np.zeros((A.size, 3))
            face[:, [i for i in range(3) if i != k]] = np.stack([A.ravel(), B.ravel()], axis=1)
            face[:, k] = sign * half[k]
            out.append(face)
    return np.vstack(out)


def _cylinder_points(radius: float, length: float, spacing: float) -> np.ndarray:
    n = max(8, int(math.ceil(2 * math.pi * radius / spacing)))
    ang = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
    zs = np.linspace(-length / 2, length / 2, max(2, int(math.ceil(length / spacing)) + 1))
    A, Z = np.meshgrid(ang, zs, indexing="ij")
    side = np.stack([radius * np.cos(A.ravel()), radius * np.sin(A.ravel()), Z.ravel()], axis=1)
    g = np.arange(-radius, radius + 1e-9, spacing)
    X, Y = np.meshgrid(g, g, indexing="ij")
    disk = np.stack([X.ravel(), Y.ravel()], axis=1)
    disk = disk[np.hypot(disk[:, 0], disk[:, 1]) <= radius]
    caps = [np.column_stack([disk, np.full(len(disk), s * length / 2)]) for s in (-1.0, 1.0)]
    return np.vstack([side, *caps])


def link_surface_points(client: int, body: int, link: int, spacing: float = BODY_SPACING) -> np.ndarray:
    """Points on a link's collision primitives, in the link's inertial frame (PyBullet's link state 0/1)."""
    out = []
    for shape in p.getCollisionShapeData(body, link, physicsClientId=client):
        kind, dims, pos, orn = shape[2], shape[3], shape[5], shape[6]
        if kind == p.GEOM_BOX:
            pts = _box_points(0.5 * np.asarray(dims[:3], float), spacing)
        elif kind == p.GEOM_CYLINDER:
            pts = _cylinder_points(float(dims[1]), float(dims[0]), spacing)
        elif kind == p.GEOM_SPHERE:
            pts = _cylinder_points(float(dims[0]), 2 * float(dims[0]), spacing)
        else:  # the HSR's collision model has only boxes and cylinders
            raise ValueError(f"collision shape type {kind} of link {link} is not sampled")
        out.append(pts @ sensors.pose_matrix(pos, orn)[:3, :3].T + np.asarray(pos, float))
    return np.vstack(out) if out else np.zeros((0, 3))


class PerceivedScene:
    """The robot's sensed collision scene; owned by :class:`~capermoma_bt.sim.robot.SimRobot`.

    Args:
        owner: the robot's :class:`~capermoma_bt.sim.collision.SceneCollisionChecker` (its client holds
            the robot's kinematic model; self-collision is checked there).
    """

    def __init__(self, owner) -> None:
        self.owner = owner
        self.voxels = VoxelScene()
        self.laser = OccupancyGrid(resolution=LASER_CELL, bounds=(-3.0, -3.0, 3.0, 3.0))
        cid, body = owner.client, owner.body
        self._links: list[int] = []
        self._names: list[str] = []
        points, link_of, group_of = [], [], []
        for name, idx in owner._link.items():
            pts = link_surface_points(cid, body, idx)
            if not len(pts):
                continue
            if name.startswith("base"):  # the base is checked against the laser map (its footprint)
                continue
            points.append(pts)
            link_of.append(np.full(len(pts), len(self._links)))
            group_of.append(np.full(len(pts), name.startswith(_HAND_PREFIXES)))
            self._links.append(idx)
            self._names.append(name)
        self._body_pts = np.vstack(points)
        self._link_of = np.concatenate(link_of)
        #: True for the hand's points (unknown blocks them), False for the arm's, torso's and head's
        self._strict = np.concatenate(group_of)
        self._palm = owner._link["hand_palm_link"]
        r = int(math.ceil(hm.BASE_RADIUS / LASER_CELL))
        dr, dc = np.mgrid[-r : r + 1, -r : r + 1]
        keep = np.hypot(dr, dc) * LASER_CELL <= hm.BASE_RADIUS
        self._disk = np.stack([dr[keep], dc[keep]], axis=1)
        #: what the hand holds, palm frame (set by a checker that carries it; cleared on opening)
        self.held: np.ndarray | None = None
        self._last_frame: tuple[float, np.ndarray] | None = None
        self._last_scan: tuple[float, np.ndarray] | None = None

    # ------------------------------------------------------------------ the robot's body
    def _posed(self, q: Mapping[str, float]) -> tuple[np.ndarray, np.ndarray]:
        """The body's sample points (map frame) and the palm's pose (4x4) at ``q``."""
        o = self.owner
        o._set(q)
        states = p.getLinkStates(
            o.body, [*self._links, self._palm], computeForwardKinematics=True, physicsClientId=o.client
        )
        pos = np.array([st[0] for st in states[:-1]])
        R = _rotations(np.array([st[1] for st in states[:-1]]))
        pts = np.einsum("nij,nj->ni", R[self._link_of], self._body_pts) + pos[self._link_of]
        palm = states[-1]
        return pts, sensors.pose_matrix(palm[4], palm[5])

    @staticmethod
    def _held_points(T_palm: np.ndarray, held: np.ndarray | None) -> np.ndarray:
        if held is None or not len(held):
            return np.zeros((0, 3))
        return held @ T_palm[:3, :3].T + T_palm[:3, 3]

    def body_points(self, q: Mapping[str, float]) -> np.ndarray:
        """The robot's body above the base and what it holds, map frame, at ``q``."""
        pts, T_palm = self._posed(q)
        return np.vstack([pts, self._held_points(T_palm, self.held)])

    # ------------------------------------------------------------------ sensing
    def on_frame(self, frame: CameraFrame, q: Mapping[str, float]) -> bool:
        """Integrate a camera frame (robot-known pose) when the camera moved or time passed; True if it did."""
        T = frame.T_map_camera
        if self._last_frame is not None:
            stamp, T0 = self._last_frame
            moved = float(np.linalg.norm(T[:3, 3] - T0[:3, 3]))
            turned = math.acos(min(1.0, max(-1.0, (float(np.trace(T0[:3, :3].T @ T[:3, :3])) - 1.0) / 2.0)))
            if moved < FRAME_MOTION_M and turned < FRAME_MOTION_RAD and frame.stamp - stamp < FRAME_PERIOD_S:
                return False
        self._last_frame = (frame.stamp, T.copy())
        self.voxels.integrate(frame.depth, frame.intrinsics.matrix(), T, robot_points=self.body_points(q))
        return True

    def on_scan(self, scan: LaserScan) -> bool:
        """Add a laser scan (robot-known pose) to the base's map when the base moved or time passed."""
        xy = scan.T_map_laser[:2, 3].copy()
        if self._last_scan is not None:
            stamp, xy0 = self._last_scan
            if float(np.linalg.norm(xy - xy0)) < SCAN_MOTION_M and scan.stamp - stamp < SCAN_PERIOD_S:
                return False
        self._last_scan = (scan.stamp, xy)
        self.laser.update_scan(scan)
        return True

    # ------------------------------------------------------------------ checking
    def checker(self, defaults: Mapping[str, float], held: np.ndarray | None) -> PerceivedCheck:
        """A check of configurations against the scene as sensed now; ``held``: palm-frame points or None."""
        self.held = None if held is None else np.asarray(held, float).reshape(-1, 3)
        # where the robot and what it holds are now, nothing else is
        self.voxels.mark_free(self.body_points(defaults))
        return PerceivedCheck(self, dict(defaults), self.held)

    def _footprint_cells(self, shape: tuple[int, ...], x: float, y: float) -> np.ndarray:
        """The laser map's cells ``(K, 2)`` the base's footprint at (x, y) covers (those on the map)."""
        rc = self.laser.world_to_cell(np.array([[x, y]]))[0] + self._disk
        inside = (rc[:, 0] >= 0) & (rc[:, 0] < shape[0]) & (rc[:, 1] >= 0) & (rc[:, 1] < shape[1])
        return rc[inside]

    def clear_footprint(self, occupied: np.ndarray, x: float | None, y: float | None) -> None:
        """Mark the cells under the base's footprint at (x, y) free in ``occupied`` (in place; None: no pose)."""
        if x is None or y is None:
            return
        rc = self._footprint_cells(occupied.shape, float(x), float(y))
        occupied[rc[:, 0], rc[:, 1]] = False

    def base_blocked(self, occupied: np.ndarray, x: float, y: float) -> bool:
        """Whether the base's footprint at (x, y) covers a cell its laser map holds occupied."""
        rc = self._footprint_cells(occupied.shape, x, y)
        return bool(occupied[rc[:, 0], rc[:, 1]].any())


class PerceivedCheck:
    """``check(q) -> bool`` against the perceived scene (True: free); ``last_contacts`` says what blocked."""

    def __init__(self, scene: PerceivedScene, defaults: dict[str, float], held: np.ndarray | None) -> None:
        self._scene = scene
        self._defaults = defaults
        self._held = held
        self._voxels = scene.voxels.snapshot()
        # where the base stands now, nothing else is: cells under its footprint that the laser map holds
        # occupied (a scan's noise at a table's edge the base stands close to) would block every
        # configuration, the present one included, and so every plan from here
        self._occupied = scene.laser.occupied().copy()
        scene.clear_footprint(self._occupied, defaults.get("odom_x_joint"), defaults.get("odom_y_joint"))
        self.last_contacts: list[tuple[str, str]] = []

    def __call__(self, q: Mapping[str, float]) -> bool:
        s = self._scene
        full = dict(self._defaults)
        full.update({k if k.endswith("_joint") else f"{k}_joint": float(v) for k, v in q.items()})
        pts, T_palm = s._posed(full)
        hits: list[tuple[str, str]] = [(f"link {a}", f"link {b}") for a, b in s.owner.self_collisions()]
        held = s._held_points(T_palm, self._held)
        codes = self._voxels.state(np.vstack([pts, held]))
        strict = np.concatenate([s._strict, np.ones(len(held), bool)])
        blocked = (codes == OCCUPIED) | (strict & (codes != FREE))
        if blocked.any():
            n_occ = int(np.count_nonzero(codes[blocked] == OCCUPIED))
            owners = np.concatenate([s._link_of, np.full(len(held), len(s._names))])[blocked]
            names = [[*s._names, "held object"][i] for i in np.unique(owners)]
            hits.append(
                (
                    ", ".join(names[:3]) + (" ..." if len(names) > 3 else ""),
                    f"perceived scene ({n_occ} occupied, {int(blocked.sum()) - n_occ} unknown voxels)",
                )
            )
        if s.base_blocked(self._occupied, full["odom_x_joint"], full["odom_y_joint"]):
            hits.append(("base", "laser map (occupied cells)"))
        self.last_contacts = hits
        return not hits


def _rotations(quats: np.ndarray) -> np.ndarray:
    """Rotation matrices (N, 3, 3) of quaternions (N, 4) in PyBullet's (x, y, z, w) order."""
    x, y, z, w = quats.T
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], axis=1),
            np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], axis=1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], axis=1),
        ],
        axis=1,
    )


class RobotCheckers:
    """The collision checkers of one :class:`~capermoma_bt.sim.robot.SimRobot`, made on first use.

    Without ``perceived_scene``: :class:`SceneCollisionChecker`, a copy of the true scene; ``attached_body``
    is a body id (the robot resolved :data:`~capermoma_bt.robot.interface.HELD_OBJECT`). With it:
    :class:`PerceivedScene`; ``attached_body`` is None or an :class:`AttachedCloud`, ``ignore_bodies``
    (simulator ids) is not used.

    Args:
        robot: the simulated robot.
        world_builder: creates the scene in a client (``open_session``); None: no checker can be made.
    """

    def __init__(self, robot, world_builder: Callable[[int], Mapping[int, int]] | None) -> None:
        self._robot, self._builder = robot, world_builder
        self._scene: SceneCollisionChecker | None = None
        self._perceived: PerceivedScene | None = None

    def scene(self) -> SceneCollisionChecker:
        """The checker client (the true scene's copy and the robot's kinematic model)."""
        if self._scene is None:
            if self._builder is None:
                raise RuntimeError("this SimRobot was built without a scene copier; use open_session()")
            self._scene = SceneCollisionChecker(self._robot, self._builder)
        return self._scene

    def perceived(self) -> PerceivedScene:
        """The robot's own scene (``perceived_scene``)."""
        if self._perceived is None:
            self._perceived = PerceivedScene(self.scene())
        return self._perceived

    def released(self) -> None:
        """The hand opened: it holds nothing now."""
        if self._perceived is not None:
            self._perceived.held = None

    def checker(
        self, ignore_bodies: Sequence[int], attached_body: object, defaults: Callable[[], Mapping[str, float]]
    ) -> Callable[[Mapping[str, float]], bool]:
        """A check of configurations (see the class doc); ``defaults()``: the robot's joints now."""
        if self._robot.sensing.perceived_scene:
            if attached_body is not None and not isinstance(attached_body, AttachedCloud):
                raise ValueError(
                    f"attached_body {attached_body!r}: with perceived_scene the checker carries only the "
                    "robot's own model of what it holds (an AttachedCloud)"
                )
            return self.perceived().checker(defaults(), None if attached_body is None else attached_body.points)
        if isinstance(attached_body, (str, AttachedCloud)):
            raise ValueError(f"attached_body {attached_body!r}: give a body id (perceived_scene is off)")
        return self.scene().checker(ignore_bodies=ignore_bodies, attached_body=attached_body)  # type: ignore[arg-type]

    def close(self) -> None:
        if self._scene is not None:
            self._scene.close()
            self._scene = None
