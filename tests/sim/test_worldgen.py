"""The world generator: every world it writes validates, is deterministic and has what issue 13 asks for."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from capermoma_bt.cli import main
from capermoma_bt.errors import UserError
from capermoma_bt.geometry import rect_corners
from capermoma_bt.robot import hsrb_model as hm
from capermoma_bt.sim.catalog import CATALOG, UNGRASPABLE_KINDS
from capermoma_bt.sim.floorplan import poly_distance
from capermoma_bt.sim.world_file import load_world
from capermoma_bt.sim.world_spec import MIN_DOORWAY_WIDTH
from capermoma_bt.sim.worldgen import TARGET_KINDS, GenOptions, generate, parse_rooms


def _room_of(spec, xy):
    return next(i for i, r in enumerate(spec.rooms) if r.min[0] <= xy[0] <= r.max[0] and r.min[1] <= xy[1] <= r.max[1])


def _check_world(path, world, options):
    spec = load_world(path)  # raises ValidationError on any problem the reader knows
    f = world.features
    lo, hi = options.rooms
    assert lo <= len(spec.rooms) == f["rooms"] <= hi
    xmin, ymin, xmax, ymax = spec.bounds()
    # doorways 0.9-1.2 m, one per inner wall, none overlapping
    inner = [w for w in spec.walls if w.doorways]
    assert len(inner) == len(spec.rooms) - 1
    for w in spec.walls:
        assert all(MIN_DOORWAY_WIDTH <= d.width <= 1.2 for d in w.doorways)
        assert all(d.center - d.width / 2 >= 0 and d.center + d.width / 2 <= w.length() for d in w.doorways)
    # furniture: realistic heights, inside the walls, never overlapping (0.9 m between pieces)
    for i, a in enumerate(spec.tables):
        assert 0.3 <= a.height <= 1.4
        cs = a.corners()
        assert cs[:, 0].min() >= xmin + 0.05 - 1e-6 and cs[:, 0].max() <= xmax - 0.05 + 1e-6
        assert cs[:, 1].min() >= ymin + 0.05 - 1e-6 and cs[:, 1].max() <= ymax - 0.05 + 1e-6
        for b in spec.tables[i + 1 :]:
            assert poly_distance(a.corners(), b.corners()) >= 0.85
    for v in (*spec.start, *(c for t in spec.tables for c in (*t.center, *t.size, t.height, t.yaw))):
        assert math.isfinite(v)
    # a target of a graspable kind on a 0.35-0.92 m support, a place region on another support
    assert spec.target.kind.label in {CATALOG[k].label for k in TARGET_KINDS}
    if options.objects:
        assert f["object"] in options.objects
    target_table = spec.table(spec.target.on)
    assert 0.35 <= target_table.height <= 0.92
    assert spec.place_target is not None and spec.place_target.on != spec.target.on
    place_table = spec.table(spec.place_target.on)
    assert 0.35 <= place_table.height <= 0.92
    assert all(o.kind.label != spec.target.kind.label for o in spec.objects)
    # the start: inside the walls, clear, in another room than the target when there are several
    assert xmin + hm.BASE_RADIUS < spec.start[0] < xmax - hm.BASE_RADIUS
    assert ymin + hm.BASE_RADIUS < spec.start[1] < ymax - hm.BASE_RADIUS
    if len(spec.rooms) > 1:
        assert _room_of(spec, spec.start[:2]) != _room_of(spec, target_table.center)
    else:
        assert math.dist(spec.start[:2], target_table.center) > 2.0
    if options.clutter:
        assert f["clutter"] == options.clutter
    return spec


@settings(max_examples=40, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    seed=st.integers(min_value=0, max_value=2**31 - 1),
    rooms=st.sampled_from([(1, 1), (2, 2), (3, 3), (4, 4), (1, 4)]),
    clutter=st.sampled_from([None, "low", "high"]),
)
@example(seed=3480, rooms=(3, 3), clutter="high")  # a free piece that fitted exactly: rounding made high < low
def test_generated_worlds_always_validate(tmp_path, seed, rooms, clutter):
    options = GenOptions(seed=seed, rooms=rooms, clutter=clutter)
    world = generate(options)
    path = tmp_path / f"gen{seed}.yaml"
    path.write_text(world.text)
    _check_world(path, world, options)


@settings(max_examples=15, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    seed=st.integers(min_value=0, max_value=10**6),
    kinds=st.lists(st.sampled_from(sorted(TARGET_KINDS)), min_size=1, max_size=3, unique=True),
)
def test_any_graspable_kind_can_be_the_target(tmp_path, seed, kinds):
    options = GenOptions(seed=seed, objects=tuple(kinds))
    world = generate(options)
    path = tmp_path / "w.yaml"
    path.write_text(world.text)
    spec = _check_world(path, world, options)
    assert spec.target.kind.label in {CATALOG[k].label for k in kinds}


def test_same_seed_same_world_other_seed_other_world():
    a, b = generate(GenOptions(seed=7)), generate(GenOptions(seed=7))
    assert a.text == b.text and a.features == b.features
    assert generate(GenOptions(seed=8)).text != a.text


def test_features_cover_what_the_issue_asks_for():
    """Over 60 seeds: all room counts, wall/corner/turned/free tables, both clutters, low and tall supports,
    off-centre place regions, decoys and a start in another room."""
    feats = [generate(GenOptions(seed=s)).features for s in range(60)]
    assert {f["rooms"] for f in feats} == {1, 2, 3, 4}
    assert {"wall", "corner", "corner_turned", "free", "free_turned"} <= {f["target_placement"] for f in feats}
    assert {f["clutter"] for f in feats} == {"low", "high"}
    heights = [f["target_height"] for f in feats]
    assert min(heights) < 0.46 and max(heights) > 0.85
    assert max(f["place_offcentre"] for f in feats) > 0.5
    assert any(f["decoy"] for f in feats) and any(f["start_in_other_room"] for f in feats)
    assert len({f["object"] for f in feats}) >= 10


def test_bad_options_are_one_clear_error():
    with pytest.raises(UserError, match="rooms go from 1 to 4"):
        GenOptions(seed=1, rooms=(0, 5))
    with pytest.raises(UserError, match="did you mean 'banana'"):
        GenOptions(seed=1, objects=("bananna",))
    with pytest.raises(UserError, match="cannot be a target"):
        GenOptions(seed=1, objects=("plate",))
    with pytest.raises(UserError, match="give a count"):
        parse_rooms("two")
    assert parse_rooms("2") == (2, 2) and parse_rooms("1-3") == (1, 3)
    assert "plate" in UNGRASPABLE_KINDS and "plate" not in TARGET_KINDS


def test_rect_corners_and_distance():
    a = rect_corners((0.0, 0.0), (2.0, 1.0), 0.0)
    assert np.allclose(a.min(0), (-1.0, -0.5)) and np.allclose(a.max(0), (1.0, 0.5))
    b = rect_corners((3.0, 0.0), (2.0, 1.0), math.pi / 2)
    assert poly_distance(a, b) == pytest.approx(1.5)
    assert poly_distance(a, rect_corners((0.5, 0.2), (1.0, 1.0), 0.7)) == 0.0


def test_cli_generate_check_show(tmp_path, capsys):
    out = tmp_path / "g.yaml"
    assert (
        main(
            [
                "world",
                "generate",
                "--seed",
                "3",
                "--rooms",
                "2",
                "--clutter",
                "high",
                "--objects",
                "banana,mug",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    assert "2 room(s)" in capsys.readouterr().out
    assert main(["world", "check", str(out)]) == 0
    assert ": ok (" in capsys.readouterr().out
    png = tmp_path / "g.png"
    assert main(["world", "show", str(out), "--png", str(png)]) == 0
    assert png.stat().st_size > 10_000
    text = out.read_text()
    assert text.startswith(
        "# gen-s3: generated by `capermoma world generate --seed 3 --rooms 2 --clutter high --objects banana,mug`"
    )
    assert main(["world", "generate", "--seed", "3", "--rooms", "5", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "rooms go from 1 to 4" in err and "Traceback" not in err
