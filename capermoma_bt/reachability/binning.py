"""How palm poses fall into the 6-D cells of a reachability map.

Position: cubic cells of ``resolution`` (0.05 m) over a box in the base frame.

Orientation: Euler angles of a *binning frame* B attached to the palm, ``R_B = R_palm @ C``,
whose x axis is the palm's closing axis (palm y), y the approach (palm z), z the palm's x:
``R_B = Rz(yaw) @ Ry(pitch) @ Rx(roll)`` (intrinsic z-y'-x'', "roll-pitch-yaw").

* ``yaw`` is outermost, so turning the base about the vertical only adds to yaw while
  ``roll``, ``pitch`` and the height stay: that is what lets the map be inverted onto the
  floor (a target fixes height, roll and pitch; the base supplies x, y and yaw).
* The Euler singularity (pitch = +-90 deg) is where the closing axis is vertical, a rare
  grasp; the common ones (from above: closing axis horizontal, roll = -90 deg; from the side
  with horizontal closing: roll = 0 or 180 deg, pitch = 0) are far from it. With the palm's own
  ZYX angles the HSR's forward-pointing hand (palm x vertical) would sit right on the singularity.

Bins: roll and yaw 16 bins of 22.5 deg, pitch 8 bins of 22.5 deg (Jauhri et al.'s sampled
maps), each *centred* on multiples of 22.5 deg so the common angles above sit mid-bin: bin
``k`` covers ``k * 22.5 deg +- 11.25 deg`` (mod 360 deg); for pitch the two half bins at +-90 deg
(closing axis vertical, where roll and yaw are degenerate anyway) are one bin, index 4.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from capermoma_bt.geometry import wrap_angle

#: C: palm frame -> binning frame (columns: palm y, palm z, palm x).
PALM_TO_BIN = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])


def palm_rpy(rotations: np.ndarray) -> np.ndarray:
    """(roll, pitch, yaw) ``(N, 3)`` of palm rotations ``(N, 3, 3)`` in the binning convention."""
    r = np.asarray(rotations, dtype=float) @ PALM_TO_BIN
    yaw = np.arctan2(r[..., 1, 0], r[..., 0, 0])
    pitch = np.arcsin(np.clip(-r[..., 2, 0], -1.0, 1.0))
    roll = np.arctan2(r[..., 2, 1], r[..., 2, 2])
    return np.stack([roll, pitch, yaw], axis=-1)


def rpy_to_palm_rotation(rpy: np.ndarray) -> np.ndarray:
    """Palm rotations ``(N, 3, 3)`` from (roll, pitch, yaw) in the binning convention (inverse of :func:`palm_rpy`)."""
    a = np.atleast_2d(np.asarray(rpy, dtype=float))
    cr, sr = np.cos(a[:, 0]), np.sin(a[:, 0])
    cp, sp = np.cos(a[:, 1]), np.sin(a[:, 1])
    cy, sy = np.cos(a[:, 2]), np.sin(a[:, 2])
    r = np.empty((len(a), 3, 3))
    r[:, 0, 0] = cy * cp
    r[:, 0, 1] = cy * sp * sr - sy * cr
    r[:, 0, 2] = cy * sp * cr + sy * sr
    r[:, 1, 0] = sy * cp
    r[:, 1, 1] = sy * sp * sr + cy * cr
    r[:, 1, 2] = sy * sp * cr - cy * sr
    r[:, 2, 0] = -sp
    r[:, 2, 1] = cp * sr
    r[:, 2, 2] = cp * cr
    return r @ PALM_TO_BIN.T


@dataclass(frozen=True)
class MapGrid:
    """The 6-D grid: position box and angle bins.

    Attributes:
        origin: (3,) lower corner of the position box in the base frame (m).
        shape_xyz: Number of position cells along x, y, z.
        resolution: Position cell size (m).
        roll_bins / pitch_bins / yaw_bins: Angle bins (16, 8, 16).
    """

    origin: tuple[float, float, float]
    shape_xyz: tuple[int, int, int]
    resolution: float = 0.05
    roll_bins: int = 16
    pitch_bins: int = 8
    yaw_bins: int = 16

    @property
    def shape(self) -> tuple[int, int, int, int, int, int]:
        return (*self.shape_xyz, self.roll_bins, self.pitch_bins, self.yaw_bins)

    @property
    def roll_step(self) -> float:
        return 2 * np.pi / self.roll_bins

    @property
    def pitch_step(self) -> float:
        return np.pi / self.pitch_bins

    @property
    def yaw_step(self) -> float:
        return 2 * np.pi / self.yaw_bins

    def position_index(self, xyz: np.ndarray) -> np.ndarray:
        """Integer cell indices ``(N, 3)``; may lie outside the box (check with :meth:`inside`)."""
        return np.floor((np.asarray(xyz, dtype=float) - np.asarray(self.origin)) / self.resolution).astype(np.int64)

    def inside(self, ijk: np.ndarray) -> np.ndarray:
        return np.all((ijk >= 0) & (ijk < np.asarray(self.shape_xyz)), axis=-1)

    def angle_index(self, rpy: np.ndarray) -> np.ndarray:
        """Bin indices ``(N, 3)`` of (roll, pitch, yaw), bins centred on multiples of the step."""
        a = np.asarray(rpy, dtype=float)
        roll = np.rint(a[..., 0] / self.roll_step).astype(np.int64) % self.roll_bins
        pitch = np.rint(a[..., 1] / self.pitch_step).astype(np.int64) % self.pitch_bins
        yaw = np.rint(a[..., 2] / self.yaw_step).astype(np.int64) % self.yaw_bins
        return np.stack([roll, pitch, yaw], axis=-1)

    def angle_centre(self, index: np.ndarray) -> np.ndarray:
        """The (roll, pitch, yaw) at the centre of angle bins ``(N, 3)``, each in [-pi, pi)."""
        i = np.asarray(index)
        roll = wrap_angle(i[..., 0] * self.roll_step)
        pitch = (i[..., 1] * self.pitch_step + np.pi / 2) % np.pi - np.pi / 2
        yaw = wrap_angle(i[..., 2] * self.yaw_step)
        return np.stack([roll, pitch, yaw], axis=-1)

    def position_centre(self, ijk: np.ndarray) -> np.ndarray:
        return np.asarray(self.origin) + (np.asarray(ijk) + 0.5) * self.resolution

    def cell_key(self, ijk: np.ndarray, angles: np.ndarray) -> np.ndarray:
        """Linear cell keys (int64) from position and angle indices."""
        idx = np.concatenate([ijk, angles], axis=-1)
        return np.ravel_multi_index(tuple(idx[..., k] for k in range(6)), self.shape)

    def unravel(self, keys: np.ndarray) -> np.ndarray:
        """Indices ``(N, 6)`` (ix, iy, iz, roll, pitch, yaw) of linear keys."""
        return np.stack(np.unravel_index(np.asarray(keys), self.shape), axis=-1)
