"""The robot's occupancy voxel map (perceived_scene): free in front of a return, occupied at it, unknown behind."""

from __future__ import annotations

import numpy as np

from capermoma_bt.mapping.voxel_scene import FREE, OCCUPIED, UNKNOWN, VoxelScene, VoxelSceneSettings

K = np.array([[80.0, 0.0, 40.0], [0.0, 80.0, 30.0], [0.0, 0.0, 1.0]])


def _camera(x: float = 0.0, height: float = 0.8) -> np.ndarray:
    """An optical frame at (x, 0, height) looking along the map's +x (z forward, x right, y down)."""
    T = np.eye(4)
    T[:3, :3] = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
    T[:3, 3] = [x, 0.0, height]
    return T


def _wall(distance: float) -> np.ndarray:
    """The depth image of a wall ``distance`` ahead of the camera, facing it."""
    return np.full((60, 80), distance, np.float32)


def test_free_before_a_return_occupied_at_it_unknown_behind_and_outside_the_view():
    scene = VoxelScene(VoxelSceneSettings(stride=2))
    scene.integrate(_wall(1.0), K, _camera())
    snap = scene.snapshot()
    ahead = np.array([[0.3, 0.0, 0.8], [0.7, 0.05, 0.8], [0.9, -0.05, 0.75]])
    assert (snap.state(ahead) == FREE).all()
    assert (snap.state(np.array([[1.005, 0.0, 0.8], [1.005, 0.1, 0.85]])) == OCCUPIED).all()
    assert (snap.state(np.array([[1.3, 0.0, 0.8]])) == UNKNOWN).all()  # behind the wall
    assert (snap.state(np.array([[0.5, 1.5, 0.8], [-0.5, 0.0, 0.8]])) == UNKNOWN).all()  # not in view
    assert (snap.state(np.array([[0.5, 0.0, 0.01], [0.5, 0.0, 5.0]])) == FREE).all()  # floor side, out of reach
    counts = scene.counts()
    assert counts["free"] > 0 and counts["occupied"] > 0 and counts["unknown"] > 0


def test_returns_on_the_robots_own_body_are_not_obstacles():
    scene = VoxelScene(VoxelSceneSettings(stride=2))
    body = np.array([[0.6, y, z] for y in np.linspace(-0.1, 0.1, 11) for z in np.linspace(0.7, 0.9, 11)])
    depth = _wall(1.0)
    depth[20:40, 30:50] = 0.6  # the arm in front of the camera
    scene.integrate(depth, K, _camera(), robot_points=body)
    snap = scene.snapshot()
    assert (snap.state(body) == FREE).all()  # the body's voxels are free: nothing else is there
    assert (snap.state(np.array([[1.005, 0.3, 0.8]])) == OCCUPIED).all()  # the wall beside it still is


def test_seen_free_clears_an_old_return_and_the_grid_grows_keeping_what_it_holds():
    scene = VoxelScene(VoxelSceneSettings(stride=2))
    scene.integrate(_wall(1.0), K, _camera())
    hit = np.array([[1.005, 0.0, 0.8]])
    assert scene.snapshot().state(hit)[0] == OCCUPIED
    for _ in range(12):  # the wall went away: the rays now pass through where it was
        scene.integrate(_wall(1.8), K, _camera())
    assert scene.snapshot().state(hit)[0] == FREE
    before = scene.shape
    scene.integrate(_wall(1.0), K, _camera(x=4.0))  # far off: the grid grows
    assert scene.shape[0] > before[0]
    snap = scene.snapshot()
    assert snap.state(np.array([[0.5, 0.0, 0.8]]))[0] == FREE  # what it knew stays
    assert snap.state(np.array([[5.005, 0.0, 0.8]]))[0] == OCCUPIED
