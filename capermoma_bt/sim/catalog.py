"""The object catalogue: the kinds a world file may name (``kind: apple``), as primitives or composites.

A kind is a :class:`ObjectKind`: one primitive (sphere, box, cylinder) or a composite of
:class:`PartSpec` primitives, with its mass and friction. :data:`CATALOG` holds the built-in kinds
(everyday objects after the YCB set); a world file's ``catalog:`` section adds its own
(:mod:`capermoma_bt.sim.world_file`). Plain numpy: no simulator here.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np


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


RED = (0.85, 0.10, 0.10, 1.0)
YELLOW = (0.95, 0.80, 0.08, 1.0)
DARK_BLUE = (0.10, 0.15, 0.55, 1.0)
BANANA_YELLOW = (0.93, 0.82, 0.22, 1.0)
BANANA_TIP = (0.35, 0.26, 0.10, 1.0)
SOUP_RED = (0.72, 0.08, 0.08, 1.0)
CAN_WHITE = (0.90, 0.88, 0.84, 1.0)
CRACKER_RED = (0.80, 0.20, 0.10, 1.0)
SUGAR_WHITE = (0.93, 0.92, 0.86, 1.0)
TIN_SILVER = (0.70, 0.72, 0.75, 1.0)
TUNA_BLUE = (0.20, 0.35, 0.70, 1.0)
PITCHER_BLUE = (0.20, 0.45, 0.78, 1.0)
MUG_RED = (0.78, 0.14, 0.14, 1.0)
MARKER_BLACK = (0.08, 0.08, 0.09, 1.0)
MARKER_GREY = (0.75, 0.75, 0.78, 1.0)
MEAT_BLUE = (0.15, 0.25, 0.60, 1.0)
GELATIN_RED = (0.86, 0.30, 0.35, 1.0)
PUDDING_BROWN = (0.45, 0.28, 0.15, 1.0)
CHEF_BLUE = (0.12, 0.30, 0.65, 1.0)
TENNIS_YELLOW = (0.82, 0.92, 0.20, 1.0)
FOAM_RED = (0.85, 0.25, 0.20, 1.0)
WOOD = (0.80, 0.65, 0.45, 1.0)
CHIPS_RED = (0.75, 0.15, 0.10, 1.0)
PLATE_WHITE = (0.95, 0.94, 0.92, 1.0)
BLEACH_WHITE = (0.94, 0.94, 0.96, 1.0)
BLEACH_CAP = (0.85, 0.55, 0.10, 1.0)


def _banana_parts(
    n: int = 7, length: float = 0.19, radius: float = 0.018, sagitta: float = 0.025
) -> tuple[PartSpec, ...]:
    """A curved banana as ``n`` upright discs along a parabola in the x-y plane (tips dark)."""
    span = length / 2.0 - radius
    parts = []
    for k in range(n):
        x = -span + 2.0 * span * k / (n - 1)
        y = sagitta * (1.0 - (x / span) ** 2)
        tip = k in (0, n - 1)
        parts.append(PartSpec("cylinder", (radius, 2.0 * radius), (x, y, radius), BANANA_TIP if tip else None))
    return tuple(parts)


def _bowl_parts(
    outer_r: float = 0.0795, height: float = 0.053, rod_r: float = 0.0095, n: int = 12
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
    x0: float, z_lo: float, z_hi: float, reach: float = 0.028, bar: float = 0.01, width: float = 0.012
) -> tuple[PartSpec, ...]:
    """A C-shaped handle on the +x side from ``x0`` (the body's surface): two arms and a bar."""
    arm_x = x0 + reach / 2.0
    return (
        PartSpec("box", (reach, width, bar), (arm_x, 0.0, z_hi - bar / 2.0)),
        PartSpec("box", (reach, width, bar), (arm_x, 0.0, z_lo + bar / 2.0)),
        PartSpec("box", (bar, width, z_hi - z_lo), (x0 + reach - bar / 2.0, 0.0, (z_lo + z_hi) / 2.0)),
    )


#: Built-in kinds. YCB sizes/masses: 006_mustard_bottle 95 x 58 x 190 mm, 0.603 kg;
#: 025_mug 117 x 81 x 81 mm (with handle), 0.118 kg. The everyday kinds after the YCB object set
#: (Calli et al., "Benchmarking in manipulation research: the YCB object and model set", IEEE RAM
#: 22(3), 2015, Table I: outer dimensions and masses) are our own primitives or composites of
#: PartSpecs (no meshes); their friction coefficients are modelling assumptions by material (YCB
#: gives none), see the table in ``docs/simulator.md``.
CATALOG: dict[str, ObjectKind] = {
    "apple": ObjectKind(
        "apple",
        "sphere",
        (0.0375,),
        mass=0.15,
        friction=0.9,
        rolling_friction=0.0005,
        spinning_friction=0.002,
        rgba=RED,
    ),
    "mustard_bottle": ObjectKind(
        "mustard_bottle",
        "composite",
        parts=(
            PartSpec("box", (0.058, 0.095, 0.150), (0.0, 0.0, 0.075)),
            PartSpec("cylinder", (0.017, 0.040), (0.0, 0.012, 0.170)),
        ),
        mass=0.603,
        friction=0.9,
        rgba=YELLOW,
    ),
    "coffee_cup": ObjectKind(
        "coffee_cup",
        "composite",
        parts=(
            PartSpec("cylinder", (0.0405, 0.081), (0.0, 0.0, 0.0405)),
            PartSpec("box", (0.036, 0.012, 0.050), (0.058, 0.0, 0.042)),
        ),
        mass=0.118,
        friction=0.9,
        rgba=DARK_BLUE,
    ),
    "green_box": ObjectKind("green_box", "box", (0.06, 0.16, 0.21), mass=0.41, rgba=(0.15, 0.60, 0.20, 1.0)),
    "white_cup": ObjectKind("white_cup", "cylinder", (0.035, 0.09), mass=0.08, rgba=(0.95, 0.95, 0.95, 1.0)),
    "grey_can": ObjectKind("grey_can", "cylinder", (0.033, 0.12), mass=0.35, rgba=(0.55, 0.56, 0.60, 1.0)),
    "orange_box": ObjectKind("orange_box", "box", (0.07, 0.07, 0.10), mass=0.2, rgba=(0.80, 0.45, 0.15, 1.0)),
    "green_ball": ObjectKind(
        "green_ball",
        "sphere",
        (0.035,),
        mass=0.06,
        friction=0.9,
        rolling_friction=0.0005,
        spinning_friction=0.002,
        rgba=(0.30, 0.75, 0.25, 1.0),
    ),
    "white_bowl": ObjectKind("white_bowl", "cylinder", (0.07, 0.05), mass=0.15, rgba=(0.92, 0.92, 0.88, 1.0)),
    "red_block": ObjectKind("red_block", "box", (0.06, 0.06, 0.06), mass=0.1, rgba=RED),
    # --- everyday kinds after YCB (number, Table I size, mass) ---
    # 011 banana, 36 x 190 mm, 66 g: a curved row of discs lying flat; grasped across its middle
    "banana": ObjectKind(
        "banana",
        "composite",
        parts=_banana_parts(),
        mass=0.066,
        friction=0.7,
        spinning_friction=0.002,
        rgba=BANANA_YELLOW,
    ),
    # 024 bowl, d 159 x 53 mm, 147 g: an open bowl (foot + 12 rods); too wide to hold across, the rim is pinched
    "bowl": ObjectKind(
        "bowl", "composite", parts=_bowl_parts(), mass=0.147, friction=0.6, rgba=(0.85, 0.20, 0.15, 1.0)
    ),
    # 005 tomato soup can, d 66 x 101 mm, 349 g: red top half, white bottom half
    "tomato_soup_can": ObjectKind(
        "tomato_soup_can",
        "composite",
        parts=(
            PartSpec("cylinder", (0.033, 0.0505), (0.0, 0.0, 0.02525), CAN_WHITE),
            PartSpec("cylinder", (0.033, 0.0505), (0.0, 0.0, 0.07575), SOUP_RED),
        ),
        mass=0.349,
        friction=0.5,
        rgba=SOUP_RED,
    ),
    # 003 cracker box, 60 x 158 x 210 mm, 411 g: held across its 60 mm side
    "cracker_box": ObjectKind("cracker_box", "box", (0.060, 0.158, 0.210), mass=0.411, friction=0.6, rgba=CRACKER_RED),
    # 004 sugar box, 38 x 89 x 175 mm, 514 g
    "sugar_box": ObjectKind("sugar_box", "box", (0.038, 0.089, 0.175), mass=0.514, friction=0.6, rgba=SUGAR_WHITE),
    # 007 tuna fish can, d 85 x 33 mm, 171 g: low and wide, held from above across its diameter
    "tuna_can": ObjectKind(
        "tuna_can",
        "composite",
        parts=(
            PartSpec("cylinder", (0.0425, 0.027), (0.0, 0.0, 0.0135), TUNA_BLUE),
            PartSpec("cylinder", (0.0425, 0.006), (0.0, 0.0, 0.030), TIN_SILVER),
        ),
        mass=0.171,
        friction=0.5,
        rgba=TUNA_BLUE,
    ),
    # 019 pitcher base, d 108 x 235 mm, 178 g: a plastic jug with a C handle; held around its body
    "pitcher": ObjectKind(
        "pitcher",
        "composite",
        parts=(
            PartSpec("cylinder", (0.054, 0.235), (0.0, 0.0, 0.1175)),
            *_c_handle(0.054, 0.07, 0.20, reach=0.04, bar=0.012, width=0.02),
        ),
        mass=0.178,
        friction=0.6,
        rgba=PITCHER_BLUE,
    ),
    # 025 mug, d 80 x 82 mm, 118 g (red, as the YCB mug is), with an open C handle
    "mug": ObjectKind(
        "mug",
        "composite",
        parts=(
            PartSpec("cylinder", (0.040, 0.082), (0.0, 0.0, 0.041)),
            *_c_handle(0.040, 0.015, 0.070, reach=0.026, bar=0.008, width=0.012),
        ),
        mass=0.118,
        friction=0.7,
        rgba=MUG_RED,
    ),
    # 040 large marker, d 18 x 121 mm, 15.8 g: lying flat (a square rod with a grey cap), held from above
    "marker": ObjectKind(
        "marker",
        "composite",
        parts=(
            PartSpec("box", (0.100, 0.018, 0.018), (-0.0105, 0.0, 0.009)),
            PartSpec("box", (0.021, 0.019, 0.019), (0.0500, 0.0, 0.0095), MARKER_GREY),
        ),
        mass=0.0158,
        friction=0.6,
        rgba=MARKER_BLACK,
    ),
    # 010 potted meat can, 50 x 97 x 82 mm, 370 g
    "potted_meat_can": ObjectKind(
        "potted_meat_can", "box", (0.050, 0.097, 0.082), mass=0.370, friction=0.5, rgba=MEAT_BLUE
    ),
    # 009 gelatin box, 28 x 85 x 73 mm, 97 g
    "gelatin_box": ObjectKind("gelatin_box", "box", (0.028, 0.085, 0.073), mass=0.097, friction=0.6, rgba=GELATIN_RED),
    # 008 pudding box, 35 x 110 x 89 mm, 187 g
    "pudding_box": ObjectKind(
        "pudding_box", "box", (0.035, 0.110, 0.089), mass=0.187, friction=0.6, rgba=PUDDING_BROWN
    ),
    # 002 master chef (coffee) can, d 102 x 139 mm, 414 g
    "master_chef_can": ObjectKind(
        "master_chef_can", "cylinder", (0.051, 0.139), mass=0.414, friction=0.5, rgba=CHEF_BLUE
    ),
    # 001 chips can, d 75 x 250 mm, 205 g
    "chips_can": ObjectKind("chips_can", "cylinder", (0.0375, 0.250), mass=0.205, friction=0.6, rgba=CHIPS_RED),
    # 056 tennis ball, d 64.7 mm, 58 g: felt (high friction), rolls
    "tennis_ball": ObjectKind(
        "tennis_ball",
        "sphere",
        (0.03235,),
        mass=0.058,
        friction=0.9,
        rolling_friction=0.001,
        spinning_friction=0.002,
        rgba=TENNIS_YELLOW,
    ),
    # 061 foam brick, 50 x 75 x 50 mm, 28 g
    "foam_brick": ObjectKind("foam_brick", "box", (0.050, 0.075, 0.050), mass=0.028, friction=0.9, rgba=FOAM_RED),
    # 036 wood block, 85 x 85 x 200 mm, 729 g
    "wood_block": ObjectKind("wood_block", "box", (0.085, 0.085, 0.200), mass=0.729, friction=0.6, rgba=WOOD),
    # 021 bleach cleanser, 250 x 98 x 65 mm, 1131 g (near the HSR's 1.2 kg payload): held across 65 mm
    "bleach_cleanser": ObjectKind(
        "bleach_cleanser",
        "composite",
        parts=(
            PartSpec("box", (0.065, 0.098, 0.225), (0.0, 0.0, 0.1125)),
            PartSpec("cylinder", (0.016, 0.025), (0.0, 0.025, 0.2375), BLEACH_CAP),
        ),
        mass=1.131,
        friction=0.6,
        rgba=BLEACH_WHITE,
    ),
    # 029 plate, d 258 x 24 mm, 279 g: NOT graspable by the HSR's hand (wider than the 135 mm opening
    # and too thin to hold at its edge from above or from the side); a distractor or a support only
    "plate": ObjectKind("plate", "cylinder", (0.129, 0.024), mass=0.279, friction=0.5, rgba=PLATE_WHITE),
}

#: Catalog kinds the HSR's hand cannot pick up (kind -> why); every other kind has a scripted grasp in
#: ``tests/sim/test_catalog_grasps.py``. A world may still name them as objects (distractors, decoys).
UNGRASPABLE_KINDS: dict[str, str] = {
    "plate": "258 mm across (the hand opens 135 mm) and 24 mm thin: no finger reaches under its edge",
    "white_bowl": "a solid disc 140 mm across and 50 mm high: wider than the 135 mm opening, no rim to pinch",
}
