"""Entropy-driven head movement during exploration (thesis section 4.2.1, eqs. 4.1-4.4).

The grayscale image is split into a ``g x g`` grid (g = 3); each cell's Shannon entropy

    H = - sum_i p_i log2 p_i                                          (4.1)

over the normalised 256-bin intensity histogram (``0 log 0 = 0``) measures how much structure
the cell holds. The head turns toward the cell of highest entropy: the information gain
``dH = H_before - H_after`` (4.2) of looking at it is largest there. The cell's indices map to
head angles by linear interpolation over the grid:

    pan  = pan_min  + l / (g - 1) * (pan_max  - pan_min)              (4.3)
    tilt = tilt_min + k / (g - 1) * (tilt_max - tilt_min)             (4.4)

with pan in [-1.57, 1.57] rad and tilt in [-0.17, 0.17] rad. The thesis calls l and k "row and
column" but pans (a horizontal motion) with l; we take l from the column and k from the row, and
count both so that the head turns *toward* the chosen cell on the HSR: head_pan's axis is +z (a
positive pan looks left) and head_tilt's axis is -y (a positive tilt looks up), so
``l = g - 1 - column`` (the left column gives pan_max) and ``k = g - 1 - row`` (the top row gives
tilt_max).

Two ways to use the angles (``mode``):

- ``"absolute"`` (the thesis): eqs. 4.3-4.4 give the head's next joint angles directly.
- ``"relative"``: the head turns by the angle to the chosen cell's centre as seen through the
  camera's field of view, from where it is, clipped to the same ranges; the head then sweeps the
  room continuously instead of jumping between the 3 x 3 absolute poses.

State, against oscillation: a target is held until the head is within ``reach_tolerance`` of it
(or ``max_wait_calls`` calls passed), then for ``dwell_calls`` more calls, so the next decision is
taken on an image seen from the new pose. A new cell is chosen only when its entropy beats the
centre cell's (what the head already looks at) by ``min_gain_bits``: otherwise the head stays.
"""

from __future__ import annotations

import math
from typing import cast

import numpy as np

from capermoma_bt.lazy_modules import lazy_module

cv2 = lazy_module("cv2")

PAN_RANGE = (-1.57, 1.57)
TILT_RANGE = (-0.17, 0.17)


def to_gray(image: np.ndarray) -> np.ndarray:
    """A uint8 grayscale image from a gray or RGB(A) image (floats are taken as 0..255)."""
    img = np.asarray(image)
    if img.ndim == 3:
        img = cv2.cvtColor(np.ascontiguousarray(img[..., :3]).astype(np.uint8), cv2.COLOR_RGB2GRAY)
    if img.dtype != np.uint8:
        img = np.clip(np.nan_to_num(img), 0, 255).astype(np.uint8)
    return img


def entropy_from_counts(counts: np.ndarray) -> np.ndarray:
    """Shannon entropy in bits (eq. 4.1) of histograms along the last axis."""
    counts = np.asarray(counts, dtype=float)
    total = counts.sum(axis=-1, keepdims=True)
    p = np.divide(counts, total, out=np.zeros_like(counts), where=total > 0)
    logp = np.log2(p, out=np.zeros_like(p), where=p > 0)
    return -(p * logp).sum(axis=-1)


def image_entropy(gray: np.ndarray) -> float:
    """Entropy (bits) of a grayscale image's 256-bin histogram."""
    counts = np.bincount(to_gray(gray).ravel(), minlength=256)
    return float(entropy_from_counts(counts))


def grid_entropies(gray: np.ndarray, grid: int = 3) -> np.ndarray:
    """The ``(grid, grid)`` entropies of the image's cells, ``[row, column]``, row 0 at the top.

    Cell edges are ``linspace(0, size, grid + 1)`` rounded down, so sizes that do not divide
    evenly are handled. One bincount over (cell, intensity) pairs does all cells at once.
    """
    img = to_gray(gray)
    h, w = img.shape
    row_of = np.searchsorted(np.linspace(0, h, grid + 1).astype(int)[1:], np.arange(h), side="right")
    col_of = np.searchsorted(np.linspace(0, w, grid + 1).astype(int)[1:], np.arange(w), side="right")
    cell = (row_of[:, None] * grid + col_of[None, :]) * 256 + img.astype(np.int64)
    counts = np.bincount(cell.ravel(), minlength=grid * grid * 256).reshape(grid * grid, 256)
    return entropy_from_counts(counts).reshape(grid, grid)


def interpolate_angle(index: int, grid: int, lo: float, hi: float) -> float:
    """Eqs. 4.3/4.4: ``lo + index / (grid - 1) * (hi - lo)``."""
    return lo + index / (grid - 1) * (hi - lo)


def cell_angles(
    row: int,
    col: int,
    grid: int = 3,
    pan_range: tuple[float, float] = PAN_RANGE,
    tilt_range: tuple[float, float] = TILT_RANGE,
) -> tuple[float, float]:
    """Absolute (pan, tilt) of grid cell ``(row, col)`` by eqs. 4.3-4.4 (index direction above)."""
    l_idx = grid - 1 - col
    k_idx = grid - 1 - row
    return (interpolate_angle(l_idx, grid, *pan_range), interpolate_angle(k_idx, grid, *tilt_range))


class EntropyHeadPolicy:
    """Chooses the head's next (pan, tilt) from image entropy, with hold and dwell.

    Args:
        grid: Grid size g (3 in the thesis).
        pan_range: (min, max) pan in rad.
        tilt_range: (min, max) tilt in rad.
        mode: ``"absolute"`` (thesis eqs. 4.3-4.4) or ``"relative"`` (see the module doc).
        hfov: Horizontal field of view (rad), used by ``"relative"``; default: the HSR's Xtion,
            2 atan(320 / 537.5) = 61.5 deg.
        vfov: Vertical field of view (rad); default 2 atan(244.6 / 536.6) = 48.9 deg.
        reach_tolerance: Joint distance (rad) at which a target counts as reached.
        dwell_calls: Calls to hold a reached target before deciding again.
        max_wait_calls: Calls after which an unreached target (e.g. a joint limit) is given up.
        min_gain_bits: Entropy margin a cell must have over the centre cell to move the head.
    """

    def __init__(
        self,
        grid: int = 3,
        pan_range: tuple[float, float] = PAN_RANGE,
        tilt_range: tuple[float, float] = TILT_RANGE,
        mode: str = "absolute",
        hfov: float = 2.0 * math.atan(320.0 / 537.5),
        vfov: float = 2.0 * math.atan(244.6 / 536.6),
        reach_tolerance: float = 0.05,
        dwell_calls: int = 3,
        max_wait_calls: int = 60,
        min_gain_bits: float = 0.05,
    ) -> None:
        if grid < 2:
            raise ValueError("grid must be at least 2")
        if mode not in ("absolute", "relative"):
            raise ValueError(f"mode must be 'absolute' or 'relative', not {mode!r}")
        self.grid, self.mode = grid, mode
        # tuple() copies a caller's list or tuple; mypy's tuple() forgets that a (min, max) pair has two items
        self.pan_range = cast("tuple[float, float]", tuple(pan_range))
        self.tilt_range = cast("tuple[float, float]", tuple(tilt_range))
        self.hfov, self.vfov = hfov, vfov
        self.reach_tolerance, self.dwell_calls = reach_tolerance, dwell_calls
        self.max_wait_calls, self.min_gain_bits = max_wait_calls, min_gain_bits
        self.target: tuple[float, float] | None = None
        self.last_entropies: np.ndarray | None = None
        self.last_cell: tuple[int, int] | None = None
        self._dwell_left = 0
        self._waited = 0

    def reset(self) -> None:
        self.target, self.last_entropies, self.last_cell = None, None, None
        self._dwell_left = self._waited = 0

    def choose_cell(self, gray: np.ndarray) -> tuple[int, int] | None:
        """The (row, col) of the highest-entropy cell, or ``None`` when it does not beat the
        centre cell by ``min_gain_bits`` (ties: the first cell in row-major order)."""
        ent = grid_entropies(gray, self.grid)
        self.last_entropies = ent
        row, col = np.unravel_index(int(np.argmax(ent)), ent.shape)
        centre = ent[self.grid // 2, self.grid // 2] if self.grid % 2 else -np.inf
        if (row, col) != (self.grid // 2, self.grid // 2) and ent[row, col] - centre < self.min_gain_bits:
            return None
        return int(row), int(col)

    def angles_for_cell(self, row: int, col: int, current_pan: float, current_tilt: float) -> tuple[float, float]:
        if self.mode == "absolute":
            return cell_angles(row, col, self.grid, self.pan_range, self.tilt_range)
        half = (self.grid - 1) / 2.0
        # Offset of the cell's centre from the image centre, as a fraction of the half-image.
        fx = (half - col) * 2.0 / self.grid
        fy = (half - row) * 2.0 / self.grid
        pan = current_pan + math.atan(fx * math.tan(self.hfov / 2.0))
        tilt = current_tilt + math.atan(fy * math.tan(self.vfov / 2.0))
        return (float(np.clip(pan, *self.pan_range)), float(np.clip(tilt, *self.tilt_range)))

    def next_target(self, gray_image: np.ndarray, current_pan: float, current_tilt: float) -> tuple[float, float]:
        """The head's next (pan, tilt) target, given the current image and head angles."""
        if self.target is not None:
            dist = max(abs(self.target[0] - current_pan), abs(self.target[1] - current_tilt))
            if dist > self.reach_tolerance and self._waited < self.max_wait_calls:
                self._waited += 1
                return self.target
            if self._dwell_left > 0:
                self._dwell_left -= 1
                return self.target
        cell = self.choose_cell(gray_image)
        self.last_cell = cell
        if cell is None:
            target = (
                self.target
                if self.target is not None
                else (float(np.clip(current_pan, *self.pan_range)), float(np.clip(current_tilt, *self.tilt_range)))
            )
        else:
            target = self.angles_for_cell(cell[0], cell[1], current_pan, current_tilt)
        self.target = target
        self._waited = 0
        self._dwell_left = self.dwell_calls
        return target
