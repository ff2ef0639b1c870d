"""A small damped-least-squares IK of the arm (base fixed) with pinocchio, to verify placements."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from capermoma_bt.reachability.reachability_map import PALM_FRAME, SAMPLED_JOINTS
from capermoma_bt.robot.hsrb_model import kinematic_urdf_path
from capermoma_bt.robot.interface import Pose2D


class ArmIK:
    def __init__(self) -> None:
        self.model = pin.buildModelFromUrdf(str(kinematic_urdf_path()))
        self.data = self.model.createData()
        self.frame = self.model.getFrameId(PALM_FRAME)
        self.arm = np.array([self.model.idx_qs[self.model.getJointId(n)] for n in SAMPLED_JOINTS])
        self.torso = self.model.idx_qs[self.model.getJointId("torso_lift_joint")]

    def fk(self, base: Pose2D, arm_q) -> np.ndarray:
        q = pin.neutral(self.model)
        q[:3] = base.x, base.y, base.theta
        q[self.arm] = arm_q
        q[self.torso] = 0.5 * q[self.arm[0]]
        pin.framesForwardKinematics(self.model, self.data, q)
        return self.data.oMf[self.frame].homogeneous.copy()

    def solve(self, base: Pose2D, seed: dict[str, float], target: np.ndarray, iters: int = 80) -> tuple[float, float]:
        """Position (m) and orientation (deg) error after DLS from ``seed``."""
        m, d = self.model, self.data
        lo, hi = m.lowerPositionLimit[self.arm], m.upperPositionLimit[self.arm]
        q = pin.neutral(m)
        q[:3] = base.x, base.y, base.theta
        q[self.arm] = [seed[n] for n in SAMPLED_JOINTS]
        goal = pin.SE3(target[:3, :3], target[:3, 3])
        weight = np.diag([1.0, 1.0, 1.0, 0.3, 0.3, 0.3])
        for _ in range(iters):
            q[self.torso] = 0.5 * q[self.arm[0]]
            pin.framesForwardKinematics(m, d, q)
            err = pin.log6(d.oMf[self.frame].actInv(goal)).vector
            jac = pin.computeFrameJacobian(m, d, q, self.frame, pin.LOCAL)[:, self.arm]
            dq = np.linalg.solve(jac.T @ weight @ jac + 1e-4 * np.eye(len(self.arm)), jac.T @ weight @ err)
            q[self.arm] = np.clip(q[self.arm] + dq, lo, hi)
        reached = self.fk(base, q[self.arm])
        dp = float(np.linalg.norm(reached[:3, 3] - target[:3, 3]))
        rel = reached[:3, :3].T @ target[:3, :3]
        ang = float(np.degrees(np.arccos(np.clip((np.trace(rel) - 1.0) / 2.0, -1.0, 1.0))))
        return dp, ang
