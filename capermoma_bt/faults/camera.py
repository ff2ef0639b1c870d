"""Faults at the camera's output: noisier depth, lost frames, late frames.

Each is a stage of the frame stream: :meth:`CameraFault.process` gets every new frame the sensor
takes (in order, once) and returns the frame to deliver, or ``None`` to deliver nothing new (the
robot keeps seeing the last delivered frame, whose stamp then lags the clock).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import replace

import numpy as np

from capermoma_bt.faults.base import Fault
from capermoma_bt.robot.interface import CameraFrame


def depth_sigma(z: np.ndarray) -> np.ndarray:
    """The structured-light sensor's axial noise (1 sigma, m) at depth ``z``: the simulator's model
    (Nguyen, Izadi and Lovell 2012), sigma = 0.0012 + 0.0019 (z - 0.4)^2."""
    return 0.0012 + 0.0019 * (z - 0.4) ** 2


class CameraFault(Fault):
    """A stage of the camera's frame stream."""

    def process(self, frame: CameraFrame, now: float) -> CameraFrame | None:
        raise NotImplementedError


class DepthNoise(CameraFault):
    """``depth_noise``: more axial noise (``scale`` times the model's sigma in all) and more drop-outs."""

    def process(self, frame: CameraFrame, now: float) -> CameraFrame | None:
        depth = np.array(frame.depth, dtype=np.float32, copy=True)
        valid = np.isfinite(depth)
        # the frame already carries the model's noise (sigma); independent noise of sigma sqrt(s^2 - 1)
        # on top makes the total s sigma
        extra = math.sqrt(max(float(self.p["scale"]) ** 2 - 1.0, 0.0))
        noise = self.rng.standard_normal(depth.shape, dtype=np.float32) * np.float32(extra)
        depth[valid] += noise[valid] * depth_sigma(depth[valid]).astype(np.float32)
        drop = self.rng.random(depth.shape, dtype=np.float32) < np.float32(self.p["dropout"])
        depth[drop] = np.nan
        intr = frame.intrinsics
        depth[~((depth >= intr.near) & (depth <= intr.far))] = np.nan
        self.count += 1
        return replace(frame, depth=depth)


class FrameDrop(CameraFault):
    """``frame_drop``: each new frame is lost with probability ``p``."""

    def process(self, frame: CameraFrame, now: float) -> CameraFrame | None:
        if self.rng.random() < float(self.p["p"]):
            self.count += 1
            return None
        return frame


class FrameDelay(CameraFault):
    """``frame_delay``: a frame taken at ``t`` is delivered at ``t + delay`` (sim time)."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self._queue: deque[CameraFrame] = deque()

    def process(self, frame: CameraFrame, now: float) -> CameraFrame | None:
        self._queue.append(frame)
        delay = float(self.p["delay"])
        out = None
        while self._queue and self._queue[0].stamp <= now - delay + 1e-9:
            out = self._queue.popleft()
        if out is not None:
            self.count += 1
        return out


#: The stages in the order a frame passes them: noise is the sensor's, loss and delay the link's.
CAMERA_ORDER = ("depth_noise", "frame_drop", "frame_delay")


class CameraChannel:
    """The frames a robot with camera faults delivers: every sensor frame passes the stages once.

    Args:
        read: the sensor's current frame (the simulator renders it at most once per sim time).
        stages: the camera faults, in :data:`CAMERA_ORDER`.
    """

    def __init__(self, read, stages: list[CameraFault]) -> None:
        self._read = read
        self._stages = stages
        self._last_raw: float | None = None
        self._delivered: CameraFrame | None = None

    def capture(self, now: float) -> None:
        """Take the sensor's frame through the stages if it is new (called after every step and on read)."""
        raw = self._read()
        if self._last_raw is not None and raw.stamp == self._last_raw:
            return
        self._last_raw = raw.stamp
        frame: CameraFrame | None = raw
        last = raw
        for stage in self._stages:
            frame = stage.process(last, now)
            if frame is None:
                break
            last = frame
        if frame is not None:
            self._delivered = frame
        elif self._delivered is None:
            # no frame has come through yet (a late or lost first frame): the camera was on before the
            # trial began, so the robot has this one from the start
            self._delivered = last

    def frame(self, now: float) -> CameraFrame:
        self.capture(now)
        assert self._delivered is not None
        return self._delivered
