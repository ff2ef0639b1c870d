"""Navigator: plans, follows within the limits, replans when the map changes, fails with a reason."""

import math

import numpy as np

from capermoma_bt.planning.navigator import Navigator, NavStatus
from capermoma_bt.robot.interface import Pose2D

RES = 0.05
ORIGIN = (0.0, 0.0)


def room(h=100, w=100):
    blocked = np.zeros((h, w), dtype=bool)
    blocked[0, :] = blocked[-1, :] = blocked[:, 0] = blocked[:, -1] = True
    return blocked


def integrate(pose: Pose2D, cmd, dt):
    vx, vy, wz = cmd
    c, s = math.cos(pose.theta), math.sin(pose.theta)
    return Pose2D(pose.x + (c * vx - s * vy) * dt, pose.y + (s * vx + c * vy) * dt, pose.theta + wz * dt)


def drive(nav, pose, grid_at, dt=0.1, max_steps=2000):
    t = 0.0
    for _ in range(max_steps):
        blocked = grid_at(t)
        step = nav.step(t, pose, blocked, RES, ORIGIN, dt)
        if step.status is not NavStatus.RUNNING:
            return step, pose, t
        assert math.hypot(step.command[0], step.command[1]) <= 0.3 + 1e-9
        assert abs(step.command[2]) <= 1.5 + 1e-9
        pose = integrate(pose, step.command, dt)
        cx, cy = int(pose.x / RES), int(pose.y / RES)
        assert not blocked[cy, cx], f"drove into a blocked cell at {pose}"
        t += dt
    raise AssertionError("navigator never finished")


def test_arrives_around_a_wall_with_final_heading():
    blocked = room()
    blocked[10:90, 50:53] = True  # a wall with a gap near the top
    nav = Navigator(Pose2D(4.0, 1.0, math.pi / 2), seed=3)
    step, pose, t = drive(nav, Pose2D(1.0, 1.0, 0.0), lambda _t: blocked)
    assert step.status is NavStatus.ARRIVED
    assert math.hypot(pose.x - 4.0, pose.y - 1.0) <= 0.05
    assert abs((pose.theta - math.pi / 2 + math.pi) % (2 * math.pi) - math.pi) <= 0.08
    assert t >= nav.path.length() / 0.3


def test_replans_when_the_map_blocks_the_path():
    base = room()

    def grid_at(t):
        g = base.copy()
        if t > 2.0:  # an obstacle appears across the straight line
            g[30:70, 60:64] = True
        return g

    nav = Navigator((4.5, 2.5), seed=1)
    step, pose, _ = drive(nav, Pose2D(0.5, 2.5, 0.0), grid_at)
    assert step.status is NavStatus.ARRIVED
    assert nav.plans >= 2


def test_unreachable_goal_fails_with_reason():
    blocked = room()
    blocked[:, 50:53] = True  # a full wall
    nav = Navigator((4.0, 2.5))
    step, _, _ = drive(nav, Pose2D(1.0, 2.5, 0.0), lambda _t: blocked)
    assert step.status is NavStatus.FAILED
    assert step.reason == "no_path"

    nav = Navigator((2.6, 2.5))  # inside the wall
    step, _, _ = drive(nav, Pose2D(1.0, 2.5, 0.0), lambda _t: blocked)
    assert step.reason == "goal_blocked"


def test_narrow_doorway_uses_the_hard_grid():
    from scipy import ndimage

    occupied = room()
    occupied[:, 50:52] = True
    occupied[45:61, 50:52] = False  # a 0.8 m doorway

    def inflate(r):
        k = int(round(r / RES))
        yy, xx = np.mgrid[-k : k + 1, -k : k + 1]
        return ndimage.binary_dilation(occupied, structure=(xx**2 + yy**2) <= k * k)

    soft, hard = inflate(0.40), inflate(0.32)
    nav = Navigator((4.0, 2.6), seed=2)
    t, pose = 0.0, Pose2D(1.0, 2.6, 0.0)
    for _ in range(1500):
        step = nav.step(t, pose, soft, RES, ORIGIN, 0.1, blocked_hard=hard)
        if step.status is not NavStatus.RUNNING:
            break
        pose = integrate(pose, step.command, 0.1)
        t += 0.1
    assert step.status is NavStatus.ARRIVED
    assert nav.on_hard_grid
