import numpy as np
import pytest

from capermoma_bt.mapping import OccupancyGrid, disk_kernel
from capermoma_bt.perception.synthetic import Box, SyntheticScene, look_at, render_frame, render_scan

ROOM = ((-2.0, -1.5, 0.0), (3.0, 1.5, 2.5))


def laser_at(x, y, yaw=0.0, z=0.2):
    T = np.eye(4)
    c, s = np.cos(yaw), np.sin(yaw)
    T[:2, :2] = [[c, -s], [s, c]]
    T[:3, 3] = (x, y, z)
    return T


def test_cells_and_world_round_trip():
    g = OccupancyGrid(resolution=0.05, bounds=(-1.0, -2.0, 1.0, 2.0))
    assert g.shape == (80, 40)
    assert g.world_to_cell([-1.0, -2.0]).tolist() == [0, 0]
    assert g.world_to_cell([0.024, 0.051]).tolist() == [41, 20]
    assert g.cell_to_world([41, 20]) == pytest.approx([0.025, 0.075])
    xy = np.random.default_rng(0).uniform(-0.99, 0.99, (20, 2))
    assert np.all(np.abs(g.cell_to_world(g.world_to_cell(xy)) - xy) <= 0.025 + 1e-12)
    assert g.unknown().all()


def test_laser_scan_marks_walls_occupied_and_the_room_free():
    scene = SyntheticScene(room=ROOM)
    g = OccupancyGrid(resolution=0.05, bounds=(-3, -3, 4, 3))
    scan = render_scan(scene, laser_at(0.0, 0.0), n_beams=720, range_max=10.0)
    g.update_scan(scan)
    occ = g.occupied()
    # Every hit lies on a wall cell; the wall x = 3 in front is seen as occupied.
    hits = scan.points_map()
    assert occ[tuple(g.world_to_cell(hits).T)].all()
    assert occ[g.world_to_cell([3.01, 0.0])[0], g.world_to_cell([3.01, 0.0])[1]]
    free = g.free()
    for p in ([1.0, 0.0], [2.9, 1.0], [0.5, -1.4], [-1.0, 1.3]):
        r, c = g.world_to_cell(p)
        assert free[r, c], p
    # Behind the 270 deg fan (x < 0 near y = 0, beyond 0.1 m) stays unknown, as does outside.
    assert g.unknown()[tuple(g.world_to_cell([-1.5, 0.0]))]
    assert g.unknown()[tuple(g.world_to_cell([3.5, 0.0]))]
    assert g.probabilities()[tuple(g.world_to_cell([3.01, 0.0]))] == pytest.approx(1 / (1 + np.exp(-0.85)))


def test_repeated_scans_are_clamped_and_no_return_beams_clear():
    g = OccupancyGrid(resolution=0.1, bounds=(-5, -5, 5, 5), max_free_range=2.0)
    scan = render_scan(SyntheticScene(), laser_at(0, 0), n_beams=90, range_max=10.0)
    assert not np.isfinite(scan.ranges).any()
    for _ in range(20):
        g.update_scan(scan)
    L = g.log_odds()
    assert L.min() == pytest.approx(-4.0)
    assert g.free()[tuple(g.world_to_cell([1.9, 0.0]))]
    assert g.unknown()[tuple(g.world_to_cell([2.2, 0.0]))]
    assert not g.occupied().any()


def test_grid_grows_without_moving_cells():
    g = OccupancyGrid(resolution=0.05, bounds=(-1, -1, 1, 1), grow_margin_m=1.0)
    scene = SyntheticScene(room=ROOM)
    g.update_scan(render_scan(scene, laser_at(0, 0), range_max=10.0))
    x0, y0, x1, y1 = g.bounds()
    assert x1 >= 3.0 and y0 <= -1.5 and y1 >= 1.5
    # The origin moved by whole cells: a cell centre is still on the 5 cm lattice.
    assert (g.origin / 0.05) == pytest.approx(np.round(g.origin / 0.05))
    fixed = OccupancyGrid(resolution=0.05, bounds=(-1, -1, 1, 1), grow=False)
    fixed.update_scan(render_scan(scene, laser_at(0, 0), range_max=10.0))
    assert fixed.shape == (40, 40) and fixed.free()[20, 30]


def test_depth_camera_sees_the_table_top_the_laser_misses():
    # A table top 0.7-0.76 m high on thin legs: the laser at 0.2 m passes underneath.
    table = Box((1.0, -0.4, 0.70), (1.6, 0.4, 0.76), (0.5, 0.3, 0.2), 3, "table")
    scene = SyntheticScene(boxes=[table], room=ROOM)
    g = OccupancyGrid(resolution=0.05, bounds=(-3, -3, 4, 3))
    g.update_scan(render_scan(scene, laser_at(0, 0), range_max=10.0))
    under = tuple(g.world_to_cell([1.3, 0.0]))
    assert g.free()[under]
    frame = render_frame(scene, look_at((0.0, 0.0, 1.1), (1.3, 0.0, 0.6)))
    g.update_depth(frame)
    for _ in range(3):  # the laser keeps seeing free space under the table
        g.update_scan(render_scan(scene, laser_at(0, 0), range_max=10.0))
    assert g.occupied()[under]
    # The floor in front of the table is free from the camera as well.
    assert g._depth[tuple(g.world_to_cell([2.0, 0.9]))] < 0  # floor beside the table
    g.clear_disk(1.3, 0.0, 0.1)
    assert g.free()[under]


def test_inflation_disk_and_plan_blocked():
    k = disk_kernel(2.0)
    assert k.shape == (5, 5) and k.sum() == 13
    g = OccupancyGrid(resolution=0.1, bounds=(0, 0, 2, 2))
    g._laser[10, 10] = 4.0
    g._laser[0:5, :] = -4.0
    blocked = g.inflate(0.3)
    assert blocked.sum() == disk_kernel(3.0).sum() == 29
    assert blocked[10, 13] and not blocked[10, 14] and not blocked[12, 13]
    pb = g.plan_blocked(0.2, 0.1)
    assert np.array_equal(pb, blocked)
    pbu = g.plan_blocked(0.2, 0.1, unknown_is_blocked=True)
    assert pbu[19, 0] and not pbu[2, 0]
    img = g.to_image()
    assert img.dtype == np.uint8 and img[-1, 0] == 255 and img[0, 0] == 128 and img[-11, 10] == 0
