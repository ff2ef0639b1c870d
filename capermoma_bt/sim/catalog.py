"""The object catalogue: the kinds a world file may name (``kind: apple``), as primitives or composites.

A kind is a :class:`ObjectKind`: one primitive (sphere, box, cylinder) or a composite of
:class:`PartSpec` primitives, with its mass and friction. :data:`CATALOG` holds the built-in kinds
(everyday objects after the YCB set), read once from the table ``catalog.yaml`` beside this module;
a world file's ``catalog:`` section adds its own (:mod:`capermoma_bt.sim.world_file`). Plain numpy: no simulator here.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import yaml


@dataclass(frozen=True)
class PartSpec:
    """One primitive of an object. ``offset`` is relative to the object's centre of mass."""

    shape: str  # sphere | box | cylinder
    dims: tuple[float, ...]  # sphere (r,), box (x, y, z), cylinder (r, h)
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rgba: tuple[float, float, float, float] | None = None


#: The most primitives a composite may have: PyBullet's ``createVisualShapeArray`` / ``createMultiBody``
#: crash (segfault, measured with pybullet 3.2.7) on compounds of more than 16 shapes.
MAX_PARTS = 16


@dataclass(frozen=True)
class ObjectKind:
    """The physical description of an object kind."""

    label: str
    shape: str  # sphere | box | cylinder | composite
    dims: tuple[float, ...] = ()
    parts: tuple[PartSpec, ...] = ()
    mass: float = 0.1
    friction: float = 0.8
    rolling_friction: float = 0.0
    spinning_friction: float = 0.001
    rgba: tuple[float, float, float, float] = (0.5, 0.5, 0.5, 1.0)

    def primitives(self) -> tuple[PartSpec, ...]:
        """The parts, offsets relative to the centre of mass (composites are re-centred)."""
        if self.shape != "composite":
            return (PartSpec(self.shape, self.dims, (0.0, 0.0, 0.0), self.rgba),)
        vols = np.array([part_volume(p.shape, p.dims) for p in self.parts])
        centres = np.array([p.offset for p in self.parts])
        com = (vols[:, None] * centres).sum(0) / vols.sum()
        return tuple(replace(p, offset=_xyz(np.array(p.offset) - com)) for p in self.parts)

    def bottom_below_com(self) -> float:
        """Distance from the centre of mass down to the lowest point (upright)."""
        return -min(o.offset[2] - part_half_height(o.shape, o.dims) for o in self.primitives())

    def footprint_radius(self) -> float:
        """Radius of a vertical cylinder around the CoM that holds the object (upright, any yaw)."""
        return max(math.hypot(o.offset[0], o.offset[1]) + part_half_width(o.shape, o.dims) for o in self.primitives())

    def height(self) -> float:
        prims = self.primitives()
        top = max(o.offset[2] + part_half_height(o.shape, o.dims) for o in prims)
        return top + self.bottom_below_com()


def _xyz(v: np.ndarray) -> tuple[float, float, float]:
    """A 3-vector as a tuple of Python floats."""
    return (float(v[0]), float(v[1]), float(v[2]))


def part_volume(shape: str, dims: Sequence[float]) -> float:
    """Volume (m^3) of one primitive."""
    if shape == "sphere":
        return 4.0 / 3.0 * math.pi * dims[0] ** 3
    if shape == "box":
        return dims[0] * dims[1] * dims[2]
    return math.pi * dims[0] ** 2 * dims[1]


def part_half_height(shape: str, dims: Sequence[float]) -> float:
    """Half the height of one primitive, upright."""
    return dims[0] if shape == "sphere" else (dims[2] / 2.0 if shape == "box" else dims[1] / 2.0)


def part_half_width(shape: str, dims: Sequence[float]) -> float:
    """Radius of a vertical cylinder around one primitive's axis that holds it (any yaw)."""
    if shape == "box":
        return math.hypot(dims[0], dims[1]) / 2.0
    return dims[0]


def _banana_parts(
    *,
    tip_rgba: tuple[float, float, float, float],
    n: int = 7,
    length: float = 0.19,
    radius: float = 0.018,
    sagitta: float = 0.025,
) -> tuple[PartSpec, ...]:
    """A curved banana as ``n`` upright discs along a parabola in the x-y plane (tips ``tip_rgba``)."""
    span = length / 2.0 - radius
    parts = []
    for k in range(n):
        x = -span + 2.0 * span * k / (n - 1)
        y = sagitta * (1.0 - (x / span) ** 2)
        tip = k in (0, n - 1)
        parts.append(PartSpec("cylinder", (radius, 2.0 * radius), (x, y, radius), tip_rgba if tip else None))
    return tuple(parts)


def _bowl_parts(
    *, outer_r: float = 0.0795, height: float = 0.053, rod_r: float = 0.0095, n: int = 12
) -> tuple[PartSpec, ...]:
    """An open bowl: a foot disc and a wall of ``n`` upright rods (a rim a hand can pinch).

    PyBullet's compound shapes hold at most 16 primitives (:data:`MAX_PARTS`), so the wall is a ring of
    rods with gaps narrower than a finger pad (28 mm) rather than a closed shell.
    """
    ring_r = outer_r - rod_r
    parts = [PartSpec("cylinder", (ring_r, 0.006), (0.0, 0.0, 0.003))]
    for k in range(n):
        a = 2.0 * math.pi * k / n
        parts.append(PartSpec("cylinder", (rod_r, height), (ring_r * math.cos(a), ring_r * math.sin(a), height / 2.0)))
    return tuple(parts)


def _c_handle(
    *, x0: float, z_lo: float, z_hi: float, reach: float = 0.028, bar: float = 0.01, width: float = 0.012
) -> tuple[PartSpec, ...]:
    """A C-shaped handle on the +x side from ``x0`` (the body's surface): two arms and a bar."""
    arm_x = x0 + reach / 2.0
    return (
        PartSpec("box", (reach, width, bar), (arm_x, 0.0, z_hi - bar / 2.0)),
        PartSpec("box", (reach, width, bar), (arm_x, 0.0, z_lo + bar / 2.0)),
        PartSpec("box", (bar, width, z_hi - z_lo), (x0 + reach - bar / 2.0, 0.0, (z_lo + z_hi) / 2.0)),
    )


#: The generators a catalogue part may name (``{make: c_handle, x0: ...}``): keyword arguments to parts.
_PART_MAKERS: dict[str, Callable[..., tuple[PartSpec, ...]]] = {
    "banana": _banana_parts,
    "bowl": _bowl_parts,
    "c_handle": _c_handle,
}


def _colour(value: str | Sequence[float], palette: Mapping[str, Sequence[float]]) -> tuple[float, float, float, float]:
    """An RGBA colour: a palette name or the four numbers."""
    r, g, b, a = palette[value] if isinstance(value, str) else value
    return (r, g, b, a)


def _parts(items: Sequence[Mapping[str, Any]], palette: Mapping[str, Sequence[float]]) -> tuple[PartSpec, ...]:
    """A composite's parts from the table: primitives, or the parts a named generator makes."""
    parts: list[PartSpec] = []
    for item in items:
        fields: dict[str, Any] = {key: _colour(v, palette) if key.endswith("rgba") else v for key, v in item.items()}
        if "make" in fields:
            parts.extend(_PART_MAKERS[fields.pop("make")](**fields))
        else:
            offset = tuple(fields.pop("offset", (0.0, 0.0, 0.0)))
            parts.append(PartSpec(fields.pop("shape"), tuple(fields.pop("dims")), offset, **fields))
    return tuple(parts)


def _read_catalog(path: Path) -> tuple[dict[str, ObjectKind], dict[str, str]]:
    """The kinds of the table file ``path`` (``catalog.yaml`` beside this module), in its order, and the
    ungraspable ones (kind -> why)."""
    table = yaml.safe_load(path.read_text(encoding="utf-8"))
    palette = table["palette"]
    kinds = {}
    for name, entry in table["kinds"].items():
        fields = dict(entry)
        if "dims" in fields:
            fields["dims"] = tuple(fields["dims"])
        if "parts" in fields:
            fields["parts"] = _parts(fields["parts"], palette)
        kinds[name] = ObjectKind(name, rgba=_colour(fields.pop("rgba"), palette), **fields)
    return kinds, dict(table["ungraspable"])


#: Built-in kinds, read once from ``catalog.yaml`` beside this module (their sizes, masses, colours
#: and sources are there): the first ones the thesis' experiments use, then everyday objects after
#: the YCB object set (Calli et al., IEEE RAM 22(3), 2015), our own primitives or composites of
#: PartSpecs (no meshes); their friction coefficients are modelling assumptions by material (YCB
#: gives none), see the table in ``docs/simulator.md``.
CATALOG: dict[str, ObjectKind]

#: Catalog kinds the HSR's hand cannot pick up (kind -> why); every other kind has a scripted grasp in
#: ``tests/sim/test_catalog_grasps.py``. A world may still name them as objects (distractors, decoys).
UNGRASPABLE_KINDS: dict[str, str]
CATALOG, UNGRASPABLE_KINDS = _read_catalog(Path(__file__).with_name("catalog.yaml"))
