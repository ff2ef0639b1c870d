"""When the simulated head camera and base laser do their work: on demand, one reading per sim time.

A real sensor streams whether anyone listens; rendering that stream in the simulator is what a
trial's wall time went on (the camera alone was ~40 % of it). :class:`SensorStreams` renders a
frame (casts a scan) only when someone reads it, and at most once per sim time. Between two ticks
(:meth:`SensorStreams.between_ticks`, called by the trial's observer after each step) it renders
ahead only the sensors that were read at the last tick, so that a skill that senses every tick
finds its frame ready and the render stays out of the skill's compute time (a skill that starts
sensing after a pause renders its first frame itself).

The readings are the same as if every tick had rendered: a frame depends only on the scene and
the sim time, never on when it was rendered, and the depth noise generator moves on as before: a
tick whose frame nobody read still draws that frame's noise (:meth:`HeadCamera.skip`), so the
frames after it get the same noise. ``eager`` (used under ``--sensing odometry``, where every scan
corrects the pose estimate that the frames are stamped with) renders and casts at every tick.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from capermoma_bt.robot.interface import CameraFrame, LaserScan
from capermoma_bt.sim.localisation import BaseLocalisation
from capermoma_bt.sim.rendering import BaseLaser, HeadCamera


@dataclass
class StreamCounts:
    """What the streams did (for profiles and tests)."""

    frames: int = 0  # frames rendered
    frames_ahead: int = 0  # of which rendered between ticks, before anyone read them
    frames_skipped: int = 0  # ticks whose frame nobody read: only its noise was drawn
    scans: int = 0  # scans cast
    scans_ahead: int = 0  # of which between ticks


class SensorStreams:
    """The camera's frames and the laser's scans, rendered when read (see the module doc).

    Args:
        render: the frame at a sim time (renders; called at most once per sim time).
        skip: draws what ``render`` would have drawn from the noise generator, for a sim time
            whose frame is not rendered.
        cast: the scan at a sim time (casts; called at most once per sim time).
        eager: render and cast at every tick, read or not.
    """

    def __init__(
        self,
        *,
        render: Callable[[float], CameraFrame],
        skip: Callable[[float], None],
        cast: Callable[[float], LaserScan],
        eager: bool = False,
    ) -> None:
        self._render, self._skip, self._cast = render, skip, cast
        self.eager = eager
        self.counts = StreamCounts()
        self._frame: CameraFrame | None = None
        self._scan: LaserScan | None = None
        self._frame_read: float | None = None  # the last sim time a frame was read
        self._scan_read: float | None = None
        self._tick: float | None = None  # the sim time of the last between_ticks
        self._owed: float | None = None  # a tick's sim time whose frame may not be rendered yet

    def frame(self, stamp: float) -> CameraFrame:
        """The frame at ``stamp`` (a read: the next tick renders ahead)."""
        self._frame_read = stamp
        return self._frame_at(stamp)

    def scan(self, stamp: float) -> LaserScan:
        """The scan at ``stamp`` (a read: the next tick casts ahead)."""
        self._scan_read = stamp
        return self._scan_at(stamp)

    def between_ticks(self, stamp: float, *, every_sensor: bool = False) -> None:
        """After the step to ``stamp``: settle the last tick's noise, render ahead what was read
        (``every_sensor``: everything, read or not)."""
        last, every = self._tick, self.eager or every_sensor
        want_frame = every or _read_since(self._frame_read, last)
        want_scan = every or _read_since(self._scan_read, last)
        self._settle(before=stamp)
        self._tick = self._owed = stamp
        if want_frame:
            self._frame_at(stamp)
            self.counts.frames_ahead += 1
        if want_scan:
            self._scan_at(stamp)
            self.counts.scans_ahead += 1

    def _frame_at(self, stamp: float) -> CameraFrame:
        if self._frame is None or self._frame.stamp != stamp:
            self._settle(before=stamp)
            self._frame = self._render(stamp)
            self.counts.frames += 1
        return self._frame

    def _scan_at(self, stamp: float) -> LaserScan:
        if self._scan is None or self._scan.stamp != stamp:
            self._scan = self._cast(stamp)
            self.counts.scans += 1
        return self._scan

    def _settle(self, before: float) -> None:
        """Before anything at ``before`` draws noise: draw the noise of an earlier tick's unrendered frame."""
        owed = self._owed
        if owed is None or owed == before:
            return
        self._owed = None
        if self._frame is None or self._frame.stamp != owed:
            self._skip(owed)
            self.counts.frames_skipped += 1


def _read_since(read: float | None, tick: float | None) -> bool:
    """Whether a reading was read at or after the last tick (before the first: at all)."""
    return read is not None and (tick is None or read >= tick)


def robot_streams(
    camera: HeadCamera,
    laser: BaseLaser,
    true_pose: Callable[[str], np.ndarray],
    loc: BaseLocalisation | None,
    *,
    on_frame: Callable[[CameraFrame], None] | None = None,
    on_scan: Callable[[LaserScan], None] | None = None,
) -> SensorStreams:
    """The streams of a :class:`~capermoma_bt.sim.robot.SimRobot`: rendered and cast from the sensors'
    true poses (``true_pose(link)``); under ``--sensing odometry`` (``loc``) every scan first corrects
    the estimate and the readings carry the poses the robot knows; then they run at every tick.
    ``on_frame``/``on_scan`` see each reading as it is made (the robot's own maps under
    ``--sensing perceived_scene`` grow with every frame and scan it takes)."""

    def render(stamp: float) -> CameraFrame:
        frame = camera.frame(stamp, true_pose("head_rgbd_sensor_link"))
        if loc is not None:
            frame = replace(frame, T_map_camera=loc.to_estimate(frame.T_map_camera))
        if on_frame is not None:
            on_frame(frame)
        return frame

    def cast(stamp: float) -> LaserScan:
        scan = laser.scan(stamp, true_pose("base_range_sensor_link"))
        if loc is not None:
            loc.on_scan(scan, np.linalg.inv(true_pose("base_link")) @ scan.T_map_laser)
            scan = replace(scan, T_map_laser=loc.to_estimate(scan.T_map_laser))
        if on_scan is not None:
            on_scan(scan)
        return scan

    return SensorStreams(render=render, skip=camera.skip, cast=cast, eager=loc is not None)
