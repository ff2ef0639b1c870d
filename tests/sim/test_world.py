"""World files: validation with file:line errors, the shipped scenarios, seeds, the CLI."""

from __future__ import annotations

import re

import pytest

from capermoma_bt.cli import main as cli_main
from capermoma_bt.errors import UserError, ValidationError
from capermoma_bt.sim.layout import resolve_world
from capermoma_bt.sim.session import open_session
from capermoma_bt.sim.world_file import load_world, shipped_worlds

BAD = """\
name: bad
walls:
  - {from: [0, 0], to: [4, 0]}
  - {from: [4, 0], to: [4, 3], colour: red}
  - {from: [4, 3], to: [0, 3], height: high}
  - from: [0, 3]
    to: [0, 0]
    doorways: [{at: 1.5, width: 0.6}]
tables:
  - {name: table, center: [2, 1.5], height: 0.5}
  - {name: side, center: [3.5, 2.5], size: [0.5, 0.5], height: 0.5}
target:
  kind: appel
  on: table
  poses: [[0, 0]]
objects:
  - {kind: grey_can, at: [3.98, 1.0]}
robot:
  start: [1.0, 1.5]
"""


def _errors(tmp_path, text):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ValidationError) as info:
        load_world(path)
    return [re.sub(r"^.*?bad\.yaml:", "", e) for e in info.value.errors]


def test_validation_reports_every_error_with_its_line(tmp_path):
    errors = _errors(tmp_path, BAD)
    assert errors[0].startswith("4:32: unknown key 'colour' in walls[1]")
    assert errors[1].startswith("5:40: walls[2].height must be a number, not 'high'")
    assert errors[2].startswith("8:33: doorway 0.6 m wide is too narrow")
    assert errors[3].startswith("10:5: tables[0] is missing 'size'")
    assert errors[4].startswith("13:9: target.kind 'appel' is not known; fix: did you mean 'apple'?")
    assert errors[5].startswith("19:10: robot.start must have 3 numbers, not 2")
    assert len(errors) == 6


def test_overlaps_and_edges_are_reported(tmp_path):
    text = BAD.replace(", colour: red", "").replace("height: high", "height: 1.2").replace("width: 0.6", "width: 1.0")
    text = text.replace(
        "{name: table, center: [2, 1.5], height: 0.5}", "{name: table, center: [2, 1.5], size: [0.6, 0.4], height: 0.5}"
    )
    text = text.replace("kind: appel", "kind: apple").replace("poses: [[0, 0]]", "poses: [[0, 0], [0.35, 0]]")
    text = text.replace("start: [1.0, 1.5]", "start: [1.9, 1.5, 0]")
    errors = _errors(tmp_path, text)
    assert errors[0].startswith("15:19: object 'apple' at (0.35, 0.0) is off the edge of table 'table'")
    assert errors[1].startswith("17:5: object 'grey_can_1' overlaps the wall of line 4")
    assert errors[2].startswith("19:10: the robot's start pose overlaps table 'table'")
    assert len(errors) == 3


def test_pose_index_out_of_range(room_world):
    spec = load_world(room_world)
    with pytest.raises(ValidationError) as info:
        resolve_world(spec, pose=5)
    assert re.search(r"room_test\.yaml:\d+:\d+: pose 5 is out of range; the file has 2 target poses", str(info.value))
    with pytest.raises(UserError, match="unknown object 'bananna'"):
        resolve_world(spec, pose=0, object_label="bananna")


@pytest.mark.parametrize("name", ["scenario1", "scenario2", "scenario3", "scenario4"])
def test_shipped_scenarios_are_valid(name):
    spec = load_world(name)
    assert len(spec.target.poses) == 5 and spec.target.kind.label == "apple"
    assert spec.place_target is not None
    labels = [o.kind.label for o in spec.objects]
    assert len(labels) >= 4
    for o in spec.objects:  # no distractor shares the targets' colours, except scenario 4's decoy
        if o.role == "distractor":
            r, g, b, _ = o.kind.rgba
            assert not (r > 0.6 and g < 0.3 and b < 0.3), o.name  # red
            assert not (r > 0.7 and g > 0.6 and b < 0.3), o.name  # yellow
            assert not (b > 0.4 and r < 0.3 and g < 0.3), o.name  # blue
    for k in range(5):
        resolve_world(spec, pose=k, seed=k)
    if name == "scenario4":
        assert len(spec.tables) >= 3
        decoys = [o for o in spec.objects if o.role == "decoy"]
        assert decoys and decoys[0].on == "decoy_table" and decoys[0].kind.rgba[0] > 0.8


def test_same_seed_same_world(room_world):
    spec = load_world("scenario2")
    a, b, c = resolve_world(spec, 1, seed=11), resolve_world(spec, 1, seed=11), resolve_world(spec, 1, seed=12)
    assert a.placements == b.placements and a.start == b.start
    assert a.placements != c.placements and a.start != c.start
    nominal = resolve_world(spec, 1, seed=None)
    assert nominal.start == spec.start
    poses = []
    for _ in range(2):
        with open_session(room_world, seed=4, camera_size=(40, 30)) as sim:
            sim.step(0.5)
            poses.append((sim.robot.base_pose(), tuple(sim.world.ground_truth.pose("apple")[0])))
    assert poses[0] == poses[1]


def test_object_label_replaces_the_target():
    spec = load_world("scenario2")
    r = resolve_world(spec, pose=3, seed=None, object_label="mustard_bottle")
    assert r.target.spec.kind.label == "mustard_bottle"
    assert r.target.spec.kind.mass == pytest.approx(0.603)
    assert r.target.spec.kind.height() == pytest.approx(0.19)


def test_cli_world_commands(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text(BAD)
    assert cli_main(["world", "check", str(bad)]) == 2
    out = capsys.readouterr().out
    assert "bad.yaml:4:32: unknown key 'colour'" in out
    assert cli_main(["world", "check", "scenario1"]) == 0
    assert cli_main(["world", "check", "no_such_world"]) == 2
    assert "no world file or shipped world named 'no_such_world'" in capsys.readouterr().err
    png = tmp_path / "s4.png"
    assert cli_main(["world", "show", "scenario4", "--png", str(png), "--pose", "3", "--seed", "2"]) == 0
    assert png.stat().st_size > 10_000
    assert cli_main(["world", "show", "scenario4", "--png", str(png), "--pose", "9"]) == 2
    assert cli_main(["world", "list"]) == 0
    assert set(shipped_worlds()) >= {"scenario1", "scenario2", "scenario3", "scenario4"}
    capsys.readouterr()
    assert cli_main(["robot", "urdf"]) == 0
    assert capsys.readouterr().out.strip().endswith("capermoma_bt/sim/assets/hsrb.urdf")


def test_ground_truth_tracks_moved_and_fallen_objects(room_world):
    with open_session(room_world, seed=None, camera_size=(40, 30)) as sim:
        gt = sim.world.ground_truth
        assert gt.displacements() == {"apple": pytest.approx(0.0, abs=1e-4)}
        import pybullet as p

        p.resetBasePositionAndOrientation(gt.target_body, [2.0, 1.0, 0.1], [0, 0, 0, 1], physicsClientId=sim.client)
        sim.step(1.0)
        assert gt.fell_to_floor("apple") and gt.displacement("apple") > 1.0 and not gt.lifted()
        assert not gt.knocked_over("apple")  # spheres have no up
        assert gt.summary()["objects"]["apple"]["fell_to_floor"] is True
