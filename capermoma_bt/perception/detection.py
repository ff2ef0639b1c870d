"""Detections and the detector plugin base class.

A detector turns one :class:`~capermoma_bt.robot.interface.CameraFrame` into a list of
:class:`Detection` values (label, score, box, mask). Detectors are plugins (entry-point group
``capermoma_bt.detectors``), so every detector class takes the same constructor:
``Detector(labels=None, rng=None, **params)``; unknown parameters are refused with one clear
line, so a typo in a tree file's detector parameters is found at load time.

Pixel convention (OpenCV's, and open3d's): pixel ``(v, u)`` (row, column) has its centre at the
continuous image coordinates ``(u, v)``; boxes are half-open, ``mask[v0:v1, u0:u1]``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from capermoma_bt.errors import UserError
from capermoma_bt.robot.interface import CameraFrame


@dataclass(frozen=True, eq=False)
class Detection:
    """One detected object instance in an image.

    Attributes:
        label: Object class name (``"apple"``, ``"mustard_bottle"``...).
        score: Confidence in [0, 1].
        box: ``(u0, v0, u1, v1)`` in pixels, half-open (``u1``/``v1`` exclusive).
        mask: ``(H, W)`` bool array of the pixels of the instance.
    """

    label: str
    score: float
    box: tuple[int, int, int, int]
    mask: np.ndarray = field(repr=False)

    def center(self) -> tuple[float, float]:
        """The box centre ``(u, v)`` in continuous pixel coordinates."""
        u0, v0, u1, v1 = self.box
        return (0.5 * (u0 + u1 - 1), 0.5 * (v0 + v1 - 1))

    def pixel_count(self) -> int:
        return int(np.count_nonzero(self.mask))


def box_from_mask(mask: np.ndarray) -> tuple[int, int, int, int] | None:
    """The tight half-open box ``(u0, v0, u1, v1)`` of a bool mask, ``None`` when empty."""
    rows = np.flatnonzero(mask.any(axis=1))
    if rows.size == 0:
        return None
    cols = np.flatnonzero(mask.any(axis=0))
    return (int(cols[0]), int(rows[0]), int(cols[-1]) + 1, int(rows[-1]) + 1)


class Detector:
    """Base class of detector plugins.

    Subclasses set :attr:`name`, declare their parameters with defaults in :attr:`defaults`
    and implement :meth:`detect`. Parameters are read from ``self.params``.

    Args:
        labels: Labels to report (``None``: every label the detector knows).
        rng: The random generator for any randomness (a seeded default when ``None``, so a
            detector is deterministic even when nobody passes one).
        **params: Detector parameters, overriding :attr:`defaults`.

    Raises:
        UserError: An unknown parameter name.
    """

    name: ClassVar[str] = "detector"
    defaults: ClassVar[Mapping[str, Any]] = {}

    def __init__(
        self, labels: Sequence[str] | None = None, rng: np.random.Generator | None = None, **params: Any
    ) -> None:
        unknown = sorted(set(params) - set(self.defaults))
        if unknown:
            raise UserError(
                f"unknown parameter(s) {', '.join(unknown)} for detector '{self.name}'; "
                f"known: {', '.join(sorted(self.defaults)) or 'none'}"
            )
        self.labels: tuple[str, ...] | None = tuple(labels) if labels is not None else None
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.params: dict[str, Any] = {**self.defaults, **params}

    def wants(self, label: str) -> bool:
        """Whether ``label`` is one this detector was asked to report."""
        return self.labels is None or label in self.labels

    def detect(self, frame: CameraFrame) -> list[Detection]:
        """Detections in ``frame``, best score first."""
        raise NotImplementedError

    def provenance(self) -> dict[str, str]:
        """What identifies this detector's behaviour beyond its name (e.g. a weights hash), for results."""
        return {}
