"""The HSR head camera's (Xtion) pinhole model at any resolution: robot facts, no simulator."""

from __future__ import annotations

from capermoma_bt.robot import hsrb_model as hm
from capermoma_bt.robot.interface import CameraIntrinsics


def xtion_intrinsics(width: int = hm.CAMERA_WIDTH, height: int = hm.CAMERA_HEIGHT) -> CameraIntrinsics:
    """The head camera's intrinsics at 640x480, scaled to ``width`` x ``height``."""
    full = CameraIntrinsics(
        hm.CAMERA_WIDTH,
        hm.CAMERA_HEIGHT,
        hm.CAMERA_FX,
        hm.CAMERA_FY,
        hm.CAMERA_CX,
        hm.CAMERA_CY,
        hm.CAMERA_NEAR,
        hm.CAMERA_FAR,
    )
    return full if (width, height) == (full.width, full.height) else full.scaled(width, height)
