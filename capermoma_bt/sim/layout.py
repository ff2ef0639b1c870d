"""Where things stand: object placements, the layout checks, and a seed's randomised layout.

:func:`place_objects` puts every object of a :class:`~capermoma_bt.sim.world_spec.WorldSpec` in the
world (the target at one of its poses); :func:`check_layout` lists, as ``file:line:col: ...; fix:
...`` lines, what overlaps in the nominal layout (the world file reader runs it at load time);
:func:`resolve_world` fixes the pose, the target object and a seed's jitter into a
:class:`ResolvedWorld`, redrawing any jitter that would make things overlap.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np

from capermoma_bt.errors import UserError, ValidationError, did_you_mean
from capermoma_bt.geometry import rect_corners
from capermoma_bt.robot import hsrb_model as hm
from capermoma_bt.sim.catalog import ObjectKind
from capermoma_bt.sim.world_spec import ObjectSpec, WallSpec, WorldSpec


def wall_boxes(spec: WorldSpec) -> list[tuple[np.ndarray, np.ndarray, float, WallSpec]]:
    """Each solid wall piece as (centre, half extents (along, across), yaw, wall)."""
    out = []
    for w in spec.walls:
        for a, b in w.segments():
            d = b - a
            out.append(
                (
                    (a + b) / 2.0,
                    np.array([np.linalg.norm(d) / 2.0 + w.thickness / 2.0, w.thickness / 2.0]),
                    math.atan2(d[1], d[0]),
                    w,
                )
            )
    return out


def _circle_box_gap(p: Sequence[float], radius: float, centre: np.ndarray, half: np.ndarray, yaw: float) -> float:
    """Distance between a circle and an oriented rectangle (negative: overlap)."""
    c, s = math.cos(yaw), math.sin(yaw)
    d = np.array(p, float) - centre
    local = np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1]])
    q = np.abs(local) - half
    outside = np.linalg.norm(np.maximum(q, 0.0))
    inside = min(max(q[0], q[1]), 0.0)
    return float(outside + inside - radius)


@dataclass(frozen=True)
class Placement:
    """Where an object ends up: CoM position, yaw."""

    spec: ObjectSpec
    xyz: tuple[float, float, float]
    yaw: float


def place_objects(
    spec: WorldSpec,
    pose_index: int,
    target_kind: ObjectKind | None = None,
    jitter: Mapping[str, tuple[float, float, float]] | None = None,
) -> list[Placement]:
    """World placements of all objects; the target (role ``target``) at ``pose_index``."""
    jitter = jitter or {}
    out = []
    tk = target_kind or spec.target.kind
    tx, ty, tyaw = spec.target.poses[pose_index]
    tgt = ObjectSpec(
        tk.label,
        tk,
        "target",
        spec.target.on,
        (tx, ty),
        None,
        tyaw,
        spec.target.pose_marks[pose_index] if spec.target.pose_marks else spec.target.mark,
    )
    for o in (tgt,) + spec.objects:
        dx, dy, dyaw = jitter.get(o.name, (0.0, 0.0, 0.0))
        if o.on is not None:
            t = spec.table(o.on)
            x, y = t.to_world((o.at[0] + dx, o.at[1] + dy))
            z = t.height + o.kind.bottom_below_com() + 0.001
            yaw = o.yaw + t.yaw + dyaw
        else:
            x, y = o.at[0] + dx, o.at[1] + dy
            z = o.z if o.z is not None else o.kind.bottom_below_com() + 0.001
            yaw = o.yaw + dyaw
        out.append(Placement(o, (x, y, z), yaw))
    return out


def layout_problems(
    spec: WorldSpec, placements: Sequence[Placement], start: tuple[float, float, float]
) -> list[tuple[str, str]]:
    """(mark, message) of every overlap: objects vs walls/each other/table edges, robot vs walls/tables."""
    problems: list[tuple[str, str]] = []
    walls = wall_boxes(spec)
    for pl in placements:
        o, rad = pl.spec, pl.spec.kind.footprint_radius()
        for centre, half, yaw, w in walls:
            if _circle_box_gap(pl.xyz[:2], rad, centre, half, yaw) < 0.0:
                problems.append(
                    (
                        o.mark,
                        f"object '{o.name}' overlaps the wall of line {w.mark.rsplit(':', 2)[1]}; "
                        f"fix: move it away from the wall",
                    )
                )
                break
        if o.on is not None:
            t = spec.table(o.on)
            c, s = math.cos(t.yaw), math.sin(t.yaw)
            d = np.array(pl.xyz[:2]) - np.array(t.center)
            local = np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1]])
            if np.any(np.abs(local) > np.array(t.size) / 2.0 - 0.5 * rad):
                problems.append(
                    (
                        o.mark,
                        f"object '{o.name}' at {tuple(round(v, 3) for v in o.at)} is off the edge "
                        f"of table '{t.name}' ({t.size[0]:g} x {t.size[1]:g} m, origin at its "
                        f"centre); fix: move it onto the top",
                    )
                )
        else:
            for t in spec.tables:
                half = np.array(t.size) / 2.0
                if (
                    _circle_box_gap(pl.xyz[:2], rad, np.array(t.center), half, t.yaw) < 0.0
                    and pl.xyz[2] - o.kind.bottom_below_com() < t.height
                ):
                    problems.append(
                        (o.mark, f"object '{o.name}' overlaps table '{t.name}'; fix: use 'on: {t.name}' or move it")
                    )
    for i, a in enumerate(placements):
        for b in placements[i + 1 :]:
            if a.spec.on != b.spec.on:
                continue
            gap = math.dist(a.xyz[:2], b.xyz[:2]) - a.spec.kind.footprint_radius() - b.spec.kind.footprint_radius()
            if gap < 0.0:
                mark = a.spec.mark if a.spec.role == "target" else b.spec.mark
                problems.append(
                    (
                        mark,
                        f"objects '{a.spec.name}' and '{b.spec.name}' overlap by {-gap * 100:.1f} cm; "
                        f"fix: move one of them",
                    )
                )
    base_r = hm.BASE_RADIUS
    for centre, half, yaw, w in walls:
        if _circle_box_gap(start[:2], base_r, centre, half, yaw) < 0.0:
            problems.append(
                (
                    spec.start_mark,
                    f"the robot's start pose overlaps the wall at line {w.mark.rsplit(':', 2)[1]}; fix: move the start",
                )
            )
    for t in spec.tables:
        if _circle_box_gap(start[:2], base_r, np.array(t.center), np.array(t.size) / 2.0, t.yaw) < 0.0:
            problems.append((spec.start_mark, f"the robot's start pose overlaps table '{t.name}'; fix: move the start"))
    return problems


def _boxes_overlap(a: np.ndarray, b: np.ndarray, margin: float = 1e-6) -> bool:
    """Whether two convex quadrilaterals (corners in order) overlap by more than ``margin`` (separating axes)."""
    for poly in (a, b):
        for i in range(4):
            edge = poly[(i + 1) % 4] - poly[i]
            axis = np.array([-edge[1], edge[0]]) / (np.linalg.norm(edge) or 1.0)
            pa, pb = a @ axis, b @ axis
            if pa.max() <= pb.min() + margin or pb.max() <= pa.min() + margin:
                return False
    return True


def _static_layout_problems(spec: WorldSpec) -> list[str]:
    """Tables that overlap each other or a wall, and things outside the walls."""
    out = []
    xmin, ymin, xmax, ymax = spec.bounds()
    inside = lambda x, y, margin=0.0: xmin + margin <= x <= xmax - margin and ymin + margin <= y <= ymax - margin  # noqa: E731
    pieces = [(rect_corners(c, 2.0 * h, yaw), w) for c, h, yaw, w in wall_boxes(spec)]
    corners = {t.name: rect_corners(t.center, t.size, t.yaw) for t in spec.tables}
    for i, t in enumerate(spec.tables):
        if not all(inside(x, y) for x, y in corners[t.name]):
            out.append(
                f"{t.mark}: table '{t.name}' is not inside the walls (x {xmin:g}..{xmax:g}, y {ymin:g}..{ymax:g});"
                f" fix: move it into the room"
            )
            continue
        for other in spec.tables[:i]:
            if _boxes_overlap(corners[t.name], corners[other.name]):
                out.append(
                    f"{t.mark}: table '{t.name}' overlaps table '{other.name}' ({other.mark}); fix: move one of them"
                )
        for piece, w in pieces:
            if _boxes_overlap(corners[t.name], piece):
                out.append(
                    f"{t.mark}: table '{t.name}' overlaps the wall of line {w.mark.rsplit(':', 2)[1]}; "
                    f"fix: move it away from the wall"
                )
                break
    if not inside(spec.start[0], spec.start[1], hm.BASE_RADIUS):
        out.append(
            f"{spec.start_mark}: the robot's start ({spec.start[0]:g}, {spec.start[1]:g}) is not inside the walls "
            f"(x {xmin:g}..{xmax:g}, y {ymin:g}..{ymax:g}); fix: start the robot in a room"
        )
    for o in spec.objects:
        if o.on is None and not inside(o.at[0], o.at[1]):
            out.append(
                f"{o.mark}: object '{o.name}' at ({o.at[0]:g}, {o.at[1]:g}) is not inside the walls; "
                f"fix: move it into the room"
            )
    return out


def check_layout(spec: WorldSpec) -> list[str]:
    """Error lines for the nominal layout of every target pose (deduplicated)."""
    out = _static_layout_problems(spec)
    if out:
        return out
    seen: set[str] = set()
    for k in range(len(spec.target.poses)):
        for mark, msg in layout_problems(spec, place_objects(spec, k), spec.start):
            line = f"{mark}: {msg}"
            if line not in seen:
                seen.add(line)
                out.append(line)
    if spec.place_target is not None:
        t = spec.table(spec.place_target.on)
        half = np.array(spec.place_target.size) / 2.0
        if np.any(np.abs(np.array(spec.place_target.center)) + half > np.array(t.size) / 2.0 + 1e-9):
            out.append(
                f"{spec.place_target.mark}: place_target does not fit on table '{t.name}'; "
                f"fix: its centre is in the table frame (origin at the top's centre)"
            )
    return out


@dataclass(frozen=True)
class ResolvedWorld:
    """A concrete layout: the spec with one target pose, one seed's jitter, one target object."""

    spec: WorldSpec
    pose_index: int
    seed: int | None
    placements: tuple[Placement, ...]
    start: tuple[float, float, float]

    @property
    def target(self) -> Placement:
        return self.placements[0]


def resolve_world(
    spec: WorldSpec, pose: int = 0, seed: int | None = None, object_label: str | None = None
) -> ResolvedWorld:
    """Fix the target pose, the target object and (when ``seed`` is given) the randomised parts."""
    n = len(spec.target.poses)
    if not 0 <= pose < n:
        raise ValidationError(
            [
                f"{spec.target.mark}: pose {pose} is out of range; the file has {n} target poses "
                f"(0..{n - 1}); fix: pass --pose between 0 and {n - 1}"
            ]
        )
    kind = spec.target.kind
    if object_label is not None:
        if object_label not in spec.catalog:
            hint = did_you_mean(object_label, spec.catalog, listing="known:")
            raise UserError(f"unknown object '{object_label}'; {hint}", where=spec.target.mark)
        kind = spec.catalog[object_label]
    nominal = place_objects(spec, pose, kind)
    if seed is None:
        return ResolvedWorld(spec, pose, None, tuple(nominal), spec.start)
    rng = np.random.default_rng(np.random.SeedSequence([seed, 7_3]))
    rz = spec.randomize
    sx, sy = _disc(rng, rz.start_xy)
    start = (spec.start[0] + sx, spec.start[1] + sy, spec.start[2] + rng.uniform(-rz.start_yaw, rz.start_yaw))
    if layout_problems(spec, [], start):
        start = spec.start
    objects = list(spec.objects)
    if rz.shuffle_distractors:
        # swap positions among the distractors on the same table
        by_table: dict[str | None, list[int]] = {}
        for i, o in enumerate(objects):
            if o.role == "distractor":
                by_table.setdefault(o.on, []).append(i)
        for idx in by_table.values():
            perm = rng.permutation(len(idx))
            spots = [(objects[i].at, objects[i].yaw) for i in idx]
            for i, k in zip(idx, perm, strict=True):
                objects[i] = replace(objects[i], at=spots[k][0], yaw=spots[k][1])
        shuffled = replace(spec, objects=tuple(objects))
        if not any(layout_problems(shuffled, place_objects(shuffled, k, kind), spec.start) for k in range(n)):
            spec = shuffled
    jitter: dict[str, tuple[float, float, float]] = {}
    base = place_objects(spec, pose, kind)
    for pl in base:
        is_target = pl.spec.role == "target"
        rxy, ryaw = (rz.target_xy, rz.target_yaw) if is_target else (rz.object_xy, rz.object_yaw)
        if rxy == 0.0 and ryaw == 0.0:
            continue
        for _ in range(20):  # resample until nothing overlaps; keep the nominal spot otherwise
            dx, dy = _disc(rng, rxy)
            trial = dict(jitter)
            trial[pl.spec.name] = (dx, dy, rng.uniform(-ryaw, ryaw))
            if not layout_problems(spec, place_objects(spec, pose, kind, trial), start):
                jitter = trial
                break
    return ResolvedWorld(spec, pose, seed, tuple(place_objects(spec, pose, kind, jitter)), start)


def _disc(rng: np.random.Generator, radius: float) -> tuple[float, float]:
    if radius <= 0.0:
        return 0.0, 0.0
    r, a = radius * math.sqrt(rng.uniform()), rng.uniform(-math.pi, math.pi)
    return r * math.cos(a), r * math.sin(a)
