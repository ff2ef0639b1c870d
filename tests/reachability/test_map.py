"""The sampled reachability map: binning, FK agreement, persistence, inversion, the shipped file."""

from __future__ import annotations

import numpy as np
import pytest

from capermoma_bt.cli import main
from capermoma_bt.reachability.binning import MapGrid, palm_rpy, rpy_to_palm_rotation
from capermoma_bt.reachability.reachability_map import ReachabilityMap
from capermoma_bt.reachability.store import SHIPPED_MAP, model_hash
from capermoma_bt.robot.interface import Pose2D

from .ik_check import ArmIK


def _rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def test_rpy_round_trip_and_yaw_invariance():
    rng = np.random.default_rng(0)
    rpy = np.column_stack(
        [rng.uniform(-np.pi, np.pi, 200), rng.uniform(-1.4, 1.4, 200), rng.uniform(-np.pi, np.pi, 200)]
    )
    rot = rpy_to_palm_rotation(rpy)
    np.testing.assert_allclose(palm_rpy(rot), rpy, atol=1e-9)
    turned = palm_rpy(np.einsum("ij,njk->nik", _rz(0.7), rot))
    np.testing.assert_allclose(turned[:, :2], rpy[:, :2], atol=1e-9)
    np.testing.assert_allclose(np.cos(turned[:, 2] - rpy[:, 2] - 0.7), 1.0, atol=1e-9)


def test_common_grasps_sit_mid_bin():
    grid = MapGrid((0, 0, 0), (1, 1, 1))
    top = np.array([[0, 1, 0], [1, 0, 0], [0, 0, -1.0]])  # approach down, closing along x
    rpy = palm_rpy(top[None])[0]
    assert rpy[0] == pytest.approx(-np.pi / 2) and rpy[1] == pytest.approx(0.0)
    np.testing.assert_array_equal(grid.angle_index(rpy), [12, 0, 0])  # closing axis along x: yaw 0
    np.testing.assert_allclose(grid.angle_centre(grid.angle_index(rpy)), rpy, atol=1e-9)


def test_cells_agree_with_pinocchio_fk(small_map):
    ik = ArmIK()
    for c in range(0, small_map.num_cells, small_map.num_cells // 25):
        pose = ik.fk(Pose2D(0.0, 0.0, 0.0), small_map.best_q[c].astype(float))
        np.testing.assert_allclose(pose[:3, 3], small_map.best_pose[c, :3], atol=1e-5)
        np.testing.assert_allclose(palm_rpy(pose[None, :3, :3])[0], small_map.best_pose[c, 3:], atol=1e-4)
        assert small_map.lookup(pose)[0] == c


def test_map_contents(small_map):
    m = small_map
    assert m.grid.resolution == 0.05 and m.grid.shape[3:] == (16, 8, 16)
    assert np.all(np.diff(m.keys) > 0)
    assert m.counts.sum() == 100_000
    assert np.all(m.manip_max >= m.manip_mean - 1e-6) and np.all(m.manip_mean >= 0)
    # the arm reaches at most ~0.5 m beyond the shoulder: palm x <= 0.83, and never behind the base centre
    assert m.best_pose[:, 0].max() < 0.85 and m.best_pose[:, 0].min() > -0.2
    assert m.inverse_offsets[-1] == m.num_cells


def test_save_load_round_trip(small_map, tmp_path):
    path = small_map.save(tmp_path / "m.npz")
    loaded = ReachabilityMap.load(path)
    assert loaded.grid == small_map.grid
    for name in (
        "keys",
        "counts",
        "manip_mean",
        "manip_max",
        "best_pose",
        "best_q",
        "inverse_order",
        "inverse_offsets",
    ):
        np.testing.assert_array_equal(getattr(loaded, name), getattr(small_map, name))
    (tmp_path / "bad.npz").write_bytes(b"not a map")
    with pytest.raises(ValueError):  # numpy refuses bytes that are no .npz archive (no pickles allowed)
        ReachabilityMap.load(tmp_path / "bad.npz")


def test_inverse_recovers_the_base(small_map):
    ik = ArmIK()
    rng = np.random.default_rng(1)
    for c in rng.choice(small_map.num_cells, 20, replace=False):
        base = Pose2D(float(rng.uniform(-2, 2)), float(rng.uniform(-2, 2)), float(rng.uniform(-3, 3)))
        target = ik.fk(base, small_map.best_q[c].astype(float))
        bases, cells = small_map.base_poses_for_target(target)
        assert c in cells
        b = bases[cells == c][0]
        assert np.hypot(b[0] - base.x, b[1] - base.y) < 1e-4
        assert np.cos(b[2] - base.theta) > 1 - 1e-8


def test_shipped_map_matches_a_fresh_build(shipped_map, small_map):
    assert SHIPPED_MAP.exists() and SHIPPED_MAP.stat().st_size < 20e6
    assert shipped_map.meta["model_hash"] == model_hash()
    assert shipped_map.grid.resolution == small_map.grid.resolution
    assert shipped_map.grid.shape[3:] == small_map.grid.shape[3:]
    assert shipped_map.best_pose.dtype == small_map.best_pose.dtype and shipped_map.best_q.shape[1] == 5
    # the small build's well-visited cells are all in the bigger shipped map
    ship = set(map(tuple, shipped_map.grid.position_centre(shipped_map.cell_indices[:, :3]).round(3).tolist()))
    sel = small_map.counts >= 3
    centres = small_map.grid.position_centre(small_map.cell_indices[sel, :3]).round(3)
    assert np.mean([tuple(c) in ship for c in centres.tolist()]) > 0.99


def test_cli_build_and_errors(tmp_path, capsys):
    out = tmp_path / "tiny.npz"
    assert main(["reachability", "build", "--samples", "3000", "--out", str(out)]) == 0
    assert ReachabilityMap.load(out).counts.sum() == 3000
    assert main(["reachability", "info", str(out)]) == 0
    assert "cells" in capsys.readouterr().out
    assert main(["reachability", "build", "--samples", "10"]) == 2
    assert main(["reachability", "build", "--samples", "3000", "--out", str(tmp_path / "x.txt")]) == 2
    assert main(["reachability", "info", str(tmp_path / "missing.npz")]) == 2
    assert "no such file" in capsys.readouterr().err
