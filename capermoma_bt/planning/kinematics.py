"""Forward kinematics, Jacobians and limits of our HSR-B model, over pinocchio.

The model is the kinematic URDF of :mod:`capermoma_bt.robot.hsrb_model` (virtual base joints
``odom_x_joint``, ``odom_y_joint``, ``odom_t_joint``, then torso, head and arm; no fingers).
pinocchio loads the torso as an independent joint, so this wrapper enforces the mimic
``torso_lift_joint = 0.5 * arm_lift_joint`` in every configuration it builds and folds the
torso's Jacobian column into ``arm_lift_joint``'s (the head rides on the torso).

Configurations travel as ``dict[str, float]`` (joint name -> position) between skills; the
arrays are pinocchio's ``q`` vectors (one entry per joint; every joint of this model has
``nq == nv == 1``).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from capermoma_bt.lazy_modules import lazy_module
from capermoma_bt.robot import hsrb_model
from capermoma_bt.robot.interface import Pose2D

if TYPE_CHECKING:
    import pinocchio

pin = lazy_module("pinocchio")  # imported when a kinematic model is built (see capermoma_bt.lazy_modules)

ConfigLike = Mapping[str, float] | np.ndarray

TORSO_JOINT = "torso_lift_joint"
ARM_LIFT_JOINT = "arm_lift_joint"


class HsrKinematics:
    """pinocchio model and data of the HSR-B with name-based access.

    Args:
        urdf_path: URDF to load; by default the kinematic model written by
            :func:`capermoma_bt.robot.hsrb_model.kinematic_urdf_path`.
    """

    def __init__(self, urdf_path: str | Path | None = None) -> None:
        path = Path(urdf_path) if urdf_path is not None else hsrb_model.kinematic_urdf_path()
        self.urdf_path = path
        self.model: pinocchio.Model = pin.buildModelFromUrdf(str(path))
        self.data: pinocchio.Data = self.model.createData()
        names = list(self.model.names)[1:]  # drop "universe"
        for jid in range(1, self.model.njoints):
            if self.model.joints[jid].nq != 1 or self.model.joints[jid].nv != 1:
                raise ValueError(f"{path}: joint {self.model.names[jid]} is not 1-DOF; unsupported")
        self.joint_names: tuple[str, ...] = tuple(names)
        self._index: dict[str, int] = {n: self.model.joints[self.model.getJointId(n)].idx_q for n in names}
        self.lower = np.array(self.model.lowerPositionLimit, dtype=float)
        self.upper = np.array(self.model.upperPositionLimit, dtype=float)
        self.velocity = np.array(self.model.velocityLimit, dtype=float)
        self._frame_ids: dict[str, int] = {}
        self._has_mimic = TORSO_JOINT in self._index and ARM_LIFT_JOINT in self._index

    # ---------------------------------------------------------------- names and limits
    def index(self, joint: str) -> int:
        """Position of ``joint`` in ``q``."""
        try:
            return self._index[joint]
        except KeyError:
            raise KeyError(f"unknown joint {joint!r}; known: {', '.join(self.joint_names)}") from None

    def indices(self, joints: Iterable[str]) -> np.ndarray:
        return np.array([self.index(j) for j in joints], dtype=int)

    def limits(self, joint: str) -> tuple[float, float]:
        """(lower, upper) position limit of ``joint``."""
        i = self.index(joint)
        return float(self.lower[i]), float(self.upper[i])

    def velocity_limit(self, joint: str) -> float:
        return float(self.velocity[self.index(joint)])

    def velocity_limits(self) -> dict[str, float]:
        """Joint velocity limits (rad/s or m/s) by name, from the URDF (= hsrb_model.JOINTS)."""
        return {n: float(self.velocity[self._index[n]]) for n in self.joint_names}

    def frame_id(self, frame: str) -> int:
        fid = self._frame_ids.get(frame)
        if fid is None:
            if not self.model.existFrame(frame):
                raise KeyError(f"unknown frame {frame!r} in {self.urdf_path.name}")
            fid = self.model.getFrameId(frame)
            self._frame_ids[frame] = fid
        return fid

    # ---------------------------------------------------------------- configurations
    def neutral(self) -> np.ndarray:
        """All joints at zero (base at the map origin), which is within every limit."""
        return np.zeros(self.model.nq)

    def apply_mimic(self, q: np.ndarray) -> np.ndarray:
        """Set the torso from the arm lift in place (``torso = 0.5 * arm_lift``); returns ``q``."""
        if self._has_mimic:
            q[self._index[TORSO_JOINT]] = hsrb_model.TORSO_RATIO * q[self._index[ARM_LIFT_JOINT]]
        return q

    def q_from_dict(self, joints: Mapping[str, float], base: ConfigLike | None = None) -> np.ndarray:
        """A ``q`` vector from named positions.

        Args:
            joints: joint name -> position; names not in the model raise KeyError. A
                ``torso_lift_joint`` entry is ignored: the torso always follows the arm lift.
            base: configuration for the joints not named (dict or array); zeros by default.
        """
        if base is None:
            q = self.neutral()
        elif isinstance(base, np.ndarray):
            q = np.array(base, dtype=float, copy=True)
        else:
            q = self.q_from_dict(base)
        for name, value in joints.items():
            q[self.index(name)] = float(value)
        return self.apply_mimic(q)

    def dict_from_q(self, q: np.ndarray, joints: Iterable[str] | None = None) -> dict[str, float]:
        """Named positions of ``q`` (all joints, or those in ``joints``)."""
        names = self.joint_names if joints is None else tuple(joints)
        return {n: float(q[self.index(n)]) for n in names}

    def as_q(self, q: ConfigLike) -> np.ndarray:
        """``q`` as an array with the mimic applied (a copy)."""
        if isinstance(q, np.ndarray):
            return self.apply_mimic(np.array(q, dtype=float, copy=True))
        return self.q_from_dict(q)

    def clamp(self, q: np.ndarray) -> np.ndarray:
        """``q`` clipped to the position limits, mimic applied (a copy)."""
        return self.apply_mimic(np.clip(q, self.lower, self.upper))

    def within_limits(self, q: ConfigLike, tol: float = 1e-9) -> bool:
        qa = self.as_q(q)
        return bool(np.all(qa >= self.lower - tol) and np.all(qa <= self.upper + tol))

    @staticmethod
    def base_dict(pose: Pose2D) -> dict[str, float]:
        """The virtual base joints for a floor pose."""
        return {"odom_x_joint": pose.x, "odom_y_joint": pose.y, "odom_t_joint": pose.theta}

    # ---------------------------------------------------------------- kinematics
    def fk(self, q: ConfigLike, frame: str) -> np.ndarray:
        """Pose (4x4) of ``frame`` in the map frame (the model's root is the map/odom frame)."""
        qa = self.as_q(q)
        fid = self.frame_id(frame)
        pin.forwardKinematics(self.model, self.data, qa)
        return pin.updateFramePlacement(self.model, self.data, fid).homogeneous.copy()

    def fk_frames(self, q: ConfigLike, frames: Sequence[str]) -> dict[str, np.ndarray]:
        """Poses of several frames from one forward pass."""
        qa = self.as_q(q)
        pin.forwardKinematics(self.model, self.data, qa)
        pin.updateFramePlacements(self.model, self.data)
        return {f: self.data.oMf[self.frame_id(f)].homogeneous.copy() for f in frames}

    def jacobian(
        self,
        q: ConfigLike,
        frame: str,
        joints: Sequence[str] | None = None,
        reference: pinocchio.ReferenceFrame | None = None,
    ) -> np.ndarray:
        """Frame Jacobian (6 x n: linear rows first, then angular), mimic folded in.

        The torso's column is added, times 0.5, to the arm lift's and then zeroed, so the
        columns are derivatives with respect to the independent joints. ``joints`` selects
        and orders columns (all joints by default). ``reference`` defaults to
        ``pin.LOCAL_WORLD_ALIGNED`` (a default argument would import pinocchio with the module).
        """
        reference = pin.LOCAL_WORLD_ALIGNED if reference is None else reference
        qa = self.as_q(q)
        fid = self.frame_id(frame)
        jac = pin.computeFrameJacobian(self.model, self.data, qa, fid, reference).copy()
        if self._has_mimic:
            it, il = self._index[TORSO_JOINT], self._index[ARM_LIFT_JOINT]
            jac[:, il] += hsrb_model.TORSO_RATIO * jac[:, it]
            jac[:, it] = 0.0
        if joints is not None:
            jac = jac[:, self.indices(joints)]
        return jac

    def frame_pose_and_jacobian(
        self,
        q: np.ndarray,
        frame: str,
        columns: np.ndarray,
        reference: pinocchio.ReferenceFrame | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Pose and selected Jacobian columns in one pass; ``q`` must already obey the mimic.

        The inner loops of IK and head solving call this; it skips the dict handling.
        ``reference`` defaults to ``pin.LOCAL_WORLD_ALIGNED``.
        """
        reference = pin.LOCAL_WORLD_ALIGNED if reference is None else reference
        fid = self.frame_id(frame)
        # computeJointJacobians runs forward kinematics (data.oMi); computeFrameJacobian
        # alone would leave the placements stale
        pin.computeJointJacobians(self.model, self.data, q)
        pose = pin.updateFramePlacement(self.model, self.data, fid).homogeneous.copy()
        jac = pin.getFrameJacobian(self.model, self.data, fid, reference)
        if self._has_mimic:
            jac = jac.copy()
            it, il = self._index[TORSO_JOINT], self._index[ARM_LIFT_JOINT]
            jac[:, il] += hsrb_model.TORSO_RATIO * jac[:, it]
        return pose, jac[:, columns]

    def manipulability(
        self, q: ConfigLike, frame: str = "hand_palm_link", joints: Sequence[str] = hsrb_model.ARM_JOINTS
    ) -> float:
        """Yoshikawa's measure sqrt(det(J J^T)) over ``joints`` (arm only by default)."""
        jac = self.jacobian(q, frame, joints)
        jjt = jac @ jac.T
        if jac.shape[1] < 6:
            # fewer joints than task dimensions: use the joint-space Gram matrix instead
            jjt = jac.T @ jac
        return float(np.sqrt(max(np.linalg.det(jjt), 0.0)))
