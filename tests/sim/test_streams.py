"""Sensors rendered on demand (capermoma_bt.sim.streams): fewer renders, the very same readings."""

from __future__ import annotations

import numpy as np

from capermoma_bt.robot.sensing import parse_sensing
from capermoma_bt.sim.session import open_session

#: The streams' bookkeeping without odometry (whose localisation casts a scan of its own at the start),
#: named: the default sensing is honest.
IDEAL = parse_sensing("ideal")


def _drive(sim, reads_at, ticks=12):
    """Tick at 10 Hz with the robot turning and its head panning; read the sensors at the given ticks."""
    r = sim.robot
    r.camera_frame()  # the first frame and scan arrive before the first tick, as in a trial
    r.laser_scan()
    r.command_joints({"head_pan_joint": 0.8, "head_tilt_joint": -0.4})
    seen = {}
    for tick in range(ticks):
        if tick in reads_at:
            frame, scan = r.camera_frame(), r.laser_scan()
            seen[tick] = (frame.stamp, frame.rgb.copy(), frame.depth.copy(), frame.segmentation.copy(), scan.ranges)
        r.set_base_velocity(0.1, 0.0, 0.4)
        sim.step(0.1)
        r.sensors_between_ticks()
    return seen, r.streams.counts


def _same(a, b):
    return (
        a[0] == b[0]
        and np.array_equal(a[1], b[1])
        and np.array_equal(a[2], b[2], equal_nan=True)
        and np.array_equal(a[3], b[3])
        and np.array_equal(a[4], b[4])
    )


def test_frames_read_after_a_pause_are_those_of_every_tick_rendered(room_world):
    every = set(range(12))
    some = {0, 1, 5, 6, 7, 11}  # sensing, a pause, sensing again (noise must not drift)
    with open_session(room_world, seed=5, camera_size=(80, 60), depth_noise=True, sensing=IDEAL) as sim:
        all_frames, all_counts = _drive(sim, every)
    with open_session(room_world, seed=5, camera_size=(80, 60), depth_noise=True, sensing=IDEAL) as sim:
        some_frames, counts = _drive(sim, some)
        state = sim.robot.joint_positions()
    for tick in some:
        assert _same(some_frames[tick], all_frames[tick]), tick
    # fewer renders: the ticks after a pause render their frame in the read; the skipped ones drew
    # their noise only
    assert counts.frames < all_counts.frames
    assert counts.frames_skipped > 0 and all_counts.frames_skipped == 0
    assert counts.frames + counts.frames_skipped == all_counts.frames
    assert counts.scans < all_counts.scans
    assert all(np.isfinite(v) for v in state.values())


def test_frames_are_rendered_ahead_only_while_someone_reads(room_world):
    with open_session(room_world, seed=5, camera_size=(80, 60), depth_noise=True, sensing=IDEAL) as sim:
        _, counts = _drive(sim, {0, 1, 2})
    # read before the first tick (t = 0) and at ticks 0-2 (t = 0, 0.1, 0.2): rendered ahead for
    # t = 0.1, 0.2 and 0.3 (the last one for nobody); t = 0.4 ... 1.1 only draw their noise, and
    # t = 1.2's frame may still be read
    assert counts.frames_ahead == 3 and counts.scans_ahead == 3
    assert counts.frames == 1 + 3 and counts.scans == 1 + 3
    assert counts.frames_skipped == 8


def test_every_sensor_renders_at_every_tick(room_world):
    with open_session(room_world, seed=5, camera_size=(80, 60), depth_noise=False, sensing=IDEAL) as sim:
        r = sim.robot
        for _ in range(5):
            sim.step(0.1)
            r.sensors_between_ticks(every_sensor=True)
        assert r.streams.counts.frames == 5 and r.streams.counts.scans == 5
        assert r.camera_frame().stamp == sim.now()
        assert r.streams.counts.frames == 5  # the read found it ready
