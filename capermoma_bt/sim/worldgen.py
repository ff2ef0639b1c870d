"""Procedural worlds: a seed in, a world file (YAML text) out, for rooms nobody tuned the robot for.

:func:`generate` turns a :class:`GenOptions` (seed, room count, clutter, target kinds) into the text of
a world file in the format of ``sim_worlds/*.yaml`` (``docs/simulator.md``) plus the world's
*features* (room count, the target table's height and placement, clutter, object kind...), which
campaigns carry into their results so that reports can break success down by them. It is pure
(no files, no globals): the same options give the same text, byte for byte.

What a world holds (``docs/simulator.md``, "Generated worlds"):

* 1-4 rectangular rooms from binary splits of the floor, each split wall with one doorway of
  0.9-1.2 m (so every room is connected), away from the wall junctions;
* furniture of realistic sizes and heights per room theme (coffee tables 0.35-0.45 m, side tables,
  desks and dining tables ~0.74 m, counters 0.86-0.92 m; chairs, plants, cabinets and boxes as
  obstacles), standing against a wall, in a corner, turned in a corner, or free (turned or not);
  pieces keep 0.9 m between them (the robot passes) and keep doorways clear;
* a target of a graspable kind (``--objects`` or every kind the hand can hold) on a support the
  robot can reach from at least one side, distractors around it (``low``: 1-3, ``high``: 4-7
  on its table, more on the others), often a decoy of a similar colour on another table;
* a place region (0.2-0.3 m) anywhere on another support, where the arm reaches from a free side;
* a start the robot must search from: in another room when there are several, else far from the
  target's table and facing away from it.

Every candidate layout is checked on a 5 cm grid (walls and furniture grown by the robot's
radius): the start, the target's and the place region's sides must be connected. A draw that
fails is redrawn from the next sub-seed (deterministic); :data:`MAX_ATTEMPTS` bound the loop.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from capermoma_bt.errors import UserError, did_you_mean
from capermoma_bt.sim.catalog import CATALOG, UNGRASPABLE_KINDS, ObjectKind
from capermoma_bt.sim.floorplan import Retry, Room, Wall, floor_plan, rounded
from capermoma_bt.sim.furnish import THEMES, Piece, ReachGrid, base_spots, furnish

#: Version of the generator: bump it when the same options start giving other worlds.
GENERATOR_VERSION = 1
#: Layout draws tried before giving up (each from its own sub-seed).
MAX_ATTEMPTS = 60

#: Farthest an object may be from the base centre and still be reached (0.45 m off the edge + 0.33 m in).
REACH = 0.78
#: Free space the start keeps around the robot.
START_CLEARANCE = 0.5

#: Catalogue kinds a generated world's target may have by default: every kind the hand can hold.
TARGET_KINDS: tuple[str, ...] = tuple(k for k in CATALOG if k not in UNGRASPABLE_KINDS)
#: Kinds the hand only holds from above (flat or low): not on supports higher than this (m).
TOP_GRASP_ONLY: dict[str, float] = {"banana": 0.75, "marker": 0.75, "tuna_can": 0.75, "bowl": 0.75}

CLUTTER = ("low", "high")


@dataclass(frozen=True)
class GenOptions:
    """What the caller fixes; everything else comes from the seed.

    Attributes:
        seed: Any integer; the same options give the same world.
        rooms: Inclusive range of the room count (1..4); the seed picks within it.
        clutter: ``low`` or ``high``; ``None``: the seed picks.
        objects: Catalogue kinds the target is drawn from (empty: :data:`TARGET_KINDS`).
    """

    seed: int
    rooms: tuple[int, int] = (1, 4)
    clutter: str | None = None
    objects: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        lo, hi = self.rooms
        if not 1 <= lo <= hi <= 4:
            raise UserError(f"--rooms {lo}-{hi}: rooms go from 1 to 4; fix: e.g. --rooms 2 or --rooms 1-4")
        if self.clutter is not None and self.clutter not in CLUTTER:
            raise UserError(f"--clutter {self.clutter!r}: use low or high")
        for k in self.objects:
            if k not in CATALOG:
                raise UserError(f"--objects: unknown kind {k!r}; {did_you_mean(k, CATALOG, listing='known:')}")
            if k in UNGRASPABLE_KINDS:
                raise UserError(f"--objects: {k!r} cannot be a target ({UNGRASPABLE_KINDS[k]}); choose another kind")


@dataclass(frozen=True)
class GeneratedWorld:
    """The generator's output: the world file's text and the features of the world."""

    text: str
    features: dict[str, Any]
    attempts: int


# ------------------------------------------------------------------------------------------
# objects
# ------------------------------------------------------------------------------------------
@dataclass
class Item:
    kind: str
    on: str
    at: tuple[float, float]  # table frame
    yaw: float
    role: str  # target | distractor | decoy


def _spot_on(
    rng: np.random.Generator,
    piece: Piece,
    kind: ObjectKind,
    taken: list[tuple[np.ndarray, float]],
    gap: float,
    accept=None,
    tries: int = 40,
) -> tuple[float, float] | None:
    rad = kind.footprint_radius()
    hx, hy = piece.size[0] / 2.0 - rad - 0.015, piece.size[1] / 2.0 - rad - 0.015
    if hx <= 0.0 or hy <= 0.0:
        return None
    for _ in range(tries):
        at = (rounded(rng.uniform(-hx, hx)), rounded(rng.uniform(-hy, hy)))
        w = piece.to_world(at)
        if any(np.linalg.norm(w - q) < rad + r + gap for q, r in taken):
            continue
        if accept is not None and not accept(w):
            continue
        return at
    return None


def _similar_kind(target: str, exclude: set[str], rng: np.random.Generator) -> str:
    """A decoy: among the two kinds closest in colour to the target, one (never the target's label)."""
    t = np.array(CATALOG[target].rgba[:3])
    names = [k for k in CATALOG if k != target and k not in exclude and CATALOG[k].label != CATALOG[target].label]
    names.sort(key=lambda k: float(np.linalg.norm(np.array(CATALOG[k].rgba[:3]) - t)))
    return names[int(rng.integers(min(2, len(names))))]


# ------------------------------------------------------------------------------------------
# the whole world
# ------------------------------------------------------------------------------------------
def generate(options: GenOptions) -> GeneratedWorld:
    """The world file (YAML text) and features for ``options``.

    Raises:
        UserError: no valid layout within :data:`MAX_ATTEMPTS` draws (not seen for the shipped ranges).
    """
    reasons: dict[str, int] = {}
    for attempt in range(MAX_ATTEMPTS):
        rng = np.random.default_rng(
            np.random.SeedSequence([int(options.seed) & 0xFFFFFFFF, GENERATOR_VERSION, attempt])
        )
        try:
            text, features = _draw(rng, options)
        except Retry as why:
            reasons[str(why)] = reasons.get(str(why), 0) + 1
            continue
        features["attempts"] = attempt + 1
        return GeneratedWorld(text, features, attempt + 1)
    raise UserError(
        f"world generate: no valid layout for seed {options.seed} in {MAX_ATTEMPTS} draws "
        f"({', '.join(f'{k}: {v}' for k, v in sorted(reasons.items()))}); fix: try another seed or "
        f"fewer rooms / other --objects"
    )


def _draw(rng: np.random.Generator, options: GenOptions) -> tuple[str, dict[str, Any]]:
    n_rooms = int(rng.integers(options.rooms[0], options.rooms[1] + 1))
    clutter = options.clutter or str(rng.choice(CLUTTER))
    target_kinds = options.objects or TARGET_KINDS
    target_kind = str(target_kinds[int(rng.integers(len(target_kinds)))])
    rooms, walls = floor_plan(rng, n_rooms, list(THEMES))
    W = max(max(w.a[0], w.b[0]) for w in walls)
    H = max(max(w.a[1], w.b[1]) for w in walls)
    pieces = furnish(rng, rooms, walls, clutter)
    grid = ReachGrid(W, H, walls, pieces)

    # the start: a free spot (clear by START_CLEARANCE), in another room than the target when there are several
    free_cells = np.argwhere(grid.clearance > START_CLEARANCE)
    if len(free_cells) == 0:
        raise Retry("no free start")
    max_h = TOP_GRASP_ONLY.get(target_kind, 10.0)
    supports = [p for p in pieces if p.support and 0.3 <= p.height <= max_h]
    if len(supports) < 2:
        raise Retry("fewer than two supports")
    order = [supports[int(k)] for k in rng.permutation(len(supports))]
    target_table = order[0]
    if n_rooms > 1:
        other_rooms = [i for i in range(n_rooms) if i != target_table.room]
        start_room = rooms[other_rooms[int(rng.integers(len(other_rooms)))]]
        cells = [c for c in free_cells if start_room.contains((grid.px[tuple(c)], grid.py[tuple(c)]))]
    else:
        tc = np.asarray(target_table.center)
        cells = [c for c in free_cells if math.dist((grid.px[tuple(c)], grid.py[tuple(c)]), tc) > 2.0]
    if not cells:
        raise Retry("no start far from the target")
    cell = cells[int(rng.integers(len(cells)))]
    start_xy = (rounded(grid.px[tuple(cell)]), rounded(grid.py[tuple(cell)]))
    if not grid.connect_from(start_xy):
        raise Retry("start not free")
    away = math.atan2(start_xy[1] - target_table.center[1], start_xy[0] - target_table.center[0])
    start_yaw = rounded(math.remainder(away + rng.uniform(-0.9, 0.9), 2.0 * math.pi))

    # the target: on a side the robot can reach
    spots = base_spots(target_table, grid)
    if not spots:
        raise Retry("target table unreachable")
    tk = CATALOG[target_kind]
    taken: list[tuple[np.ndarray, float]] = []
    t_at = _spot_on(
        rng, target_table, tk, taken, 0.0, accept=lambda w: min(np.linalg.norm(w - s) for s in spots) <= REACH
    )
    if t_at is None:
        raise Retry("no reachable spot for the target")
    t_yaw = rounded(rng.uniform(-math.pi, math.pi)) if tk.shape != "sphere" else 0.0
    t_world = target_table.to_world(t_at)
    taken.append((t_world, tk.footprint_radius() + 0.04))  # room for the fingers around the target
    items = [Item(target_kind, target_table.name, t_at, t_yaw, "target")]

    # the place region: anywhere on another support where the arm reaches from a free side
    place_table = None
    for cand in order[1:]:
        cand_spots = base_spots(cand, grid)
        if cand_spots:
            place_table, place_spots = cand, cand_spots
            break
    if place_table is None:
        raise Retry("no reachable place support")
    side = rounded(min(rng.uniform(0.2, 0.3), place_table.size[0] - 0.04, place_table.size[1] - 0.04), 2)
    hx, hy = place_table.size[0] / 2.0 - side / 2.0 - 0.01, place_table.size[1] / 2.0 - side / 2.0 - 0.01
    region = None
    for _ in range(40):
        c = (rounded(rng.uniform(-hx, hx)), rounded(rng.uniform(-hy, hy)))
        if min(np.linalg.norm(place_table.to_world(c) - s) for s in place_spots) <= REACH - 0.05:
            region = c
            break
    if region is None:
        raise Retry("no reachable place region")
    place_taken = [(place_table.to_world(region), side * 0.75)]

    # distractors and a decoy
    n_on_target = int(rng.integers(1, 4)) if clutter == "low" else int(rng.integers(4, 8))
    n_elsewhere = int(rng.integers(0, 3)) if clutter == "low" else int(rng.integers(2, 6))
    pool = [k for k in CATALOG if CATALOG[k].label != tk.label]
    for _ in range(n_on_target):
        k = pool[int(rng.integers(len(pool)))]
        at = _spot_on(rng, target_table, CATALOG[k], taken, 0.02)
        if at is not None:
            taken.append((target_table.to_world(at), CATALOG[k].footprint_radius()))
            items.append(Item(k, target_table.name, at, rounded(rng.uniform(-math.pi, math.pi)), "distractor"))
    others = [p for p in pieces if p.support and p is not target_table]
    taken_on: dict[str, list[tuple[np.ndarray, float]]] = {p.name: [] for p in others}
    taken_on[place_table.name] = list(place_taken)
    decoy = False
    if others and rng.uniform() < 0.7:
        k = _similar_kind(target_kind, set(), rng)
        host = others[int(rng.integers(len(others)))]
        at = _spot_on(rng, host, CATALOG[k], taken_on[host.name], 0.02)
        if at is not None:
            taken_on[host.name].append((host.to_world(at), CATALOG[k].footprint_radius()))
            items.append(Item(k, host.name, at, rounded(rng.uniform(-math.pi, math.pi)), "decoy"))
            decoy = True
    for _ in range(n_elsewhere if others else 0):
        k = pool[int(rng.integers(len(pool)))]
        host = others[int(rng.integers(len(others)))]
        at = _spot_on(rng, host, CATALOG[k], taken_on[host.name], 0.02)
        if at is not None:
            taken_on[host.name].append((host.to_world(at), CATALOG[k].footprint_radius()))
            items.append(Item(k, host.name, at, rounded(rng.uniform(-math.pi, math.pi)), "distractor"))

    region_off = math.hypot(
        region[0] / max(place_table.size[0] / 2.0, 1e-6), region[1] / max(place_table.size[1] / 2.0, 1e-6)
    ) / math.sqrt(2.0)
    start_room_index = next(i for i, r in enumerate(rooms) if r.contains(start_xy))
    features = {
        "generator_version": GENERATOR_VERSION,
        "seed": int(options.seed),
        "rooms": n_rooms,
        "clutter": clutter,
        "object": target_kind,
        "target_support": target_table.kind,
        "target_height": target_table.height,
        "target_placement": target_table.mode,
        "against_wall": target_table.mode in ("wall", "corner", "corner_turned"),
        "in_corner": target_table.mode.startswith("corner"),
        "turned": abs(math.remainder(target_table.yaw, math.pi / 2.0)) > 0.05,
        "place_support": place_table.kind,
        "place_height": place_table.height,
        "place_placement": place_table.mode,
        "place_offcentre": rounded(region_off, 2),
        "start_in_other_room": start_room_index != target_table.room,
        "decoy": decoy,
        "n_tables": len(pieces),
        "n_objects": len(items),
        "min_doorway": min((w for wall in walls for _, w in wall.doorways), default=None),
    }
    text = _yaml(
        options,
        rooms,
        walls,
        pieces,
        items,
        (start_xy[0], start_xy[1], start_yaw),
        (place_table.name, region, side),
        features,
    )
    return text, features


# ------------------------------------------------------------------------------------------
# writing the file
# ------------------------------------------------------------------------------------------
def _n(v: float) -> str:
    out = f"{rounded(v):.3f}".rstrip("0").rstrip(".")
    return "0" if out in ("-0", "") else out


def _v(values: Sequence[float]) -> str:
    return "[" + ", ".join(_n(v) for v in values) + "]"


def command_line(options: GenOptions) -> str:
    """The ``capermoma world generate`` arguments that reproduce ``options``."""
    parts = [f"--seed {options.seed}"]
    lo, hi = options.rooms
    parts.append(f"--rooms {lo}" if lo == hi else f"--rooms {lo}-{hi}")
    if options.clutter:
        parts.append(f"--clutter {options.clutter}")
    if options.objects:
        parts.append("--objects " + ",".join(options.objects))
    return " ".join(parts)


def _yaml(
    options: GenOptions,
    rooms: list[Room],
    walls: list[Wall],
    pieces: list[Piece],
    items: list[Item],
    start: tuple[float, float, float],
    place: tuple[str, tuple[float, float], float],
    features: dict[str, Any],
) -> str:
    name = f"gen-s{options.seed}"
    feats = ", ".join(f"{k}={v}" for k, v in features.items() if k not in ("generator_version", "seed"))
    lines = [
        f"# {name}: generated by `capermoma world generate {command_line(options)}`",
        f"# (capermoma_bt.sim.worldgen, generator version {GENERATOR_VERSION}). Schema: docs/simulator.md.",
        f"# features: {feats}",
        f"name: {name}",
        f'description: "Generated world, seed {options.seed}: {len(rooms)} room(s), clutter {features["clutter"]}, '
        f'target {features["object"]} on a {features["target_support"]} ({features["target_placement"]})."',
        "rooms:",
    ]
    lines += [f"  - {{name: {r.name}, min: {_v(r.lo)}, max: {_v(r.hi)}}}" for r in rooms]
    lines.append("walls:")
    for w in walls:
        if not w.doorways:
            lines.append(f"  - {{from: {_v(w.a)}, to: {_v(w.b)}}}")
        else:
            doors = ", ".join(f"{{at: {_n(c)}, width: {_n(d)}}}" for c, d in w.doorways)
            lines += [f"  - from: {_v(w.a)}", f"    to: {_v(w.b)}", f"    doorways: [{doors}]"]
    lines.append("tables:")
    for p in pieces:
        lines.append(
            f"  - {{name: {p.name}, center: {_v(p.center)}, size: {_v(p.size)}, height: {_n(p.height)}, "
            f"yaw: {_n(p.yaw)}, color: {_v(p.rgba)}}}  # {p.mode}, room {p.room + 1}"
            + ("" if p.support else ", obstacle")
        )
    target = items[0]
    lines += [
        "target:",
        f"  kind: {target.kind}",
        f"  on: {target.on}",
        "  poses:",
        f"    - {_v((*target.at, target.yaw))}",
    ]
    if len(items) > 1:
        lines.append("objects:")
        for it in items[1:]:
            role = ", role: decoy" if it.role == "decoy" else ""
            lines.append(f"  - {{kind: {it.kind}{role}, on: {it.on}, at: {_v(it.at)}, yaw: {_n(it.yaw)}}}")
    lines += [
        "robot:",
        f"  start: {_v(start)}  # x, y, yaw of base_footprint",
        f"place_target: {{on: {place[0]}, center: {_v(place[1])}, size: {_v((place[2], place[2]))}}}",
    ]
    return "\n".join(lines) + "\n"


def parse_rooms(text: str) -> tuple[int, int]:
    """``--rooms`` as ``N`` or ``LO-HI`` -> (lo, hi)."""
    try:
        if "-" in text:
            lo, hi = (int(v) for v in text.split("-", 1))
        else:
            lo = hi = int(text)
    except ValueError:
        raise UserError(f"--rooms {text!r}: give a count (2) or a range (1-4)") from None
    return lo, hi
