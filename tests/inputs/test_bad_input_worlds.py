"""World files with bad bytes, tags, huge or non-finite numbers, missing keys and impossible layouts."""

from __future__ import annotations

import re

import pytest

from capermoma_bt.errors import ValidationError
from capermoma_bt.sim.world_file import load_world

GOOD = """\
name: room
rooms:
  - {name: left, min: [0, 0], max: [3, 4]}
  - {name: right, min: [3, 0], max: [6, 4]}
walls:
  - {from: [0, 0], to: [6, 0]}
  - {from: [6, 0], to: [6, 4]}
  - {from: [6, 4], to: [0, 4]}
  - {from: [0, 4], to: [0, 0]}
  - from: [3, 0]
    to: [3, 4]
    doorways: [{at: 1.0, width: 1.0}]
tables:
  - {name: table, center: [1.5, 2.5], size: [0.8, 0.6], height: 0.5}
  - {name: side, center: [4.5, 3.2], size: [0.5, 0.5], height: 0.45}
target:
  kind: apple
  on: table
  poses: [[0, 0], [0.2, 0.1]]
objects:
  - {kind: grey_can, on: table, at: [-0.25, 0.15]}
robot:
  start: [4.5, 1.0, 0.0]
"""


def _errors(tmp_path, text: str | bytes) -> list[str]:
    path = tmp_path / "w.yaml"
    path.write_bytes(text.encode("utf-8") if isinstance(text, str) else text)
    with pytest.raises(ValidationError) as info:
        load_world(path)
    for line in info.value.errors:
        assert "\n" not in line
        assert re.match(r"^.*w\.yaml(:\d+:\d+)?: ", line), line
    return [re.sub(r"^.*?w\.yaml:", "", e) for e in info.value.errors]


def test_the_base_world_is_valid(tmp_path):
    path = tmp_path / "w.yaml"
    path.write_text(GOOD)
    spec = load_world(path)
    assert len(spec.tables) == 2 and len(spec.rooms) == 2


@pytest.mark.parametrize("char", ["\x00", "\x07", "\x1b", "\x7f", "\x9b"])
def test_control_characters_are_refused_with_their_place(tmp_path, char):
    errors = _errors(tmp_path, GOOD.replace("name: room", f"name: ro{char}om"))
    assert len(errors) == 1
    assert errors[0].startswith("1:9: ") and f"U+{ord(char):04X}" in errors[0]


def test_non_utf8_and_utf16_are_refused(tmp_path):
    errors = _errors(tmp_path, GOOD.encode().replace(b"name: room", b"name: r\xf6om"))
    assert errors == ["1:8: byte 0xf6 is not UTF-8 text; save the file as UTF-8"]
    errors = _errors(tmp_path, GOOD.encode("utf-16-le"))
    assert "looks like UTF-16 or UTF-32 text without a byte-order mark" in errors[0]


def test_a_400_digit_integer_is_refused(tmp_path):
    errors = _errors(tmp_path, GOOD.replace("height: 0.45", "height: " + "9" * 400))
    assert errors == ["15:64: tables[1].height is a number of 400 characters; fix: give a real value"]


@pytest.mark.parametrize("key", ["walls", "tables", "target", "robot"])
def test_a_missing_required_key_is_reported_as_missing(tmp_path, key):
    lines = GOOD.splitlines(keepends=True)
    start = next(i for i, line in enumerate(lines) if line.startswith(f"{key}:"))
    end = next((i for i in range(start + 1, len(lines)) if not lines[i].startswith(" ")), len(lines))
    text = "".join(lines[:start] + lines[end:])
    if key == "tables":  # the target and the object stand on a table: only the missing key is asked for
        text = text.replace("  - {kind: grey_can, on: table, at: [-0.25, 0.15]}\n", "")
    errors = _errors(tmp_path, text)
    assert f"1:1: the world is missing '{key}'; fix: add '{key}:'" in errors


@pytest.mark.parametrize(
    "tagged,message",
    [
        ("!custom 0.5", "YAML tag '!custom' is refused"),
        ("!!int abc", "'abc' is not a valid int"),
        ("!!python/object:os.system 1", "YAML tag '!!python/object:os.system' is refused"),
        ("!!binary aGVsbG8=", "YAML tag '!!binary' is refused"),
    ],
)
def test_yaml_tags_are_refused(tmp_path, tagged, message):
    errors = _errors(tmp_path, GOOD.replace("height: 0.45", f"height: {tagged}"))
    assert len(errors) == 1 and errors[0].startswith("15:64: tables[1].height") and message in errors[0]


def test_deep_nesting_is_refused(tmp_path):
    errors = _errors(tmp_path, GOOD.replace("height: 0.45", "height: " + "[" * 50 + "]" * 50))
    assert errors[0].startswith("15:") and "nest more than 20 levels deep" in errors[0]
    errors = _errors(tmp_path, GOOD + "description: " + "[" * 200_000 + "]" * 200_000 + "\n")
    assert "nest" in errors[0]


@pytest.mark.parametrize(
    "place", ["walls", "table center", "table size", "pose", "start", "color", "doorway", "randomize", "joint"]
)
@pytest.mark.parametrize("value", [".nan", ".inf", "-.inf", "1e400", "1e9"])
def test_nan_inf_and_absurd_magnitudes_are_refused_anywhere(tmp_path, place, value):
    text = {
        "walls": GOOD.replace("{from: [6, 0], to: [6, 4]}", f"{{from: [6, 0], to: [6, {value}]}}"),
        "table center": GOOD.replace("center: [1.5, 2.5]", f"center: [{value}, 2.5]"),
        "table size": GOOD.replace("size: [0.8, 0.6]", f"size: [0.8, {value}]"),
        "pose": GOOD.replace("[0.2, 0.1]]", f"[0.2, {value}]]"),
        "start": GOOD.replace("start: [4.5, 1.0, 0.0]", f"start: [4.5, 1.0, {value}]"),
        "color": GOOD.replace("height: 0.45}", f"height: 0.45, color: [0.5, {value}, 0.5]}}"),
        "doorway": GOOD.replace("{at: 1.0, width: 1.0}", f"{{at: 1.0, width: {value}}}"),
        "randomize": GOOD + f"randomize: {{start_xy: {value}}}\n",
        "joint": GOOD.replace(
            "start: [4.5, 1.0, 0.0]", f"start: [4.5, 1.0, 0.0]\n  joints: {{arm_lift_joint: {value}}}"
        ),
    }[place]
    errors = _errors(tmp_path, text)
    assert errors, place
    assert any("not a finite number" in e or "outside" in e or "must be" in e for e in errors), errors


def test_two_tables_at_one_spot_are_refused(tmp_path):
    text = GOOD.replace("{name: side, center: [4.5, 3.2]", "{name: side, center: [1.6, 2.4]")
    errors = _errors(tmp_path, text)
    assert any(e.startswith("15:5: table 'side' overlaps table 'table' (") and "w.yaml:14:5)" in e for e in errors), (
        errors
    )


def test_a_table_in_a_wall_is_refused(tmp_path):
    errors = _errors(tmp_path, GOOD.replace("center: [4.5, 3.2]", "center: [3.1, 3.2]"))
    assert any(e.startswith("15:5: table 'side' overlaps the wall of line 10") for e in errors), errors


def test_overlapping_doorways_are_refused(tmp_path):
    errors = _errors(
        tmp_path,
        GOOD.replace("doorways: [{at: 1.0, width: 1.0}]", "doorways: [{at: 1.0, width: 1.0}, {at: 1.6, width: 1.0}]"),
    )
    assert len(errors) == 1
    assert errors[0].startswith("12:44: doorway at 1.6 m overlaps the doorway at 1 m (")
    assert errors[0].endswith("w.yaml:12:16); fix: merge them into one wider doorway or move one")


def test_a_room_with_min_above_max_is_refused(tmp_path):
    errors = _errors(tmp_path, GOOD.replace("min: [3, 0], max: [6, 4]", "min: [6, 0], max: [3, 4]"))
    assert errors == [
        "4:37: rooms[1] has max [3.0, 4.0] not above min [6.0, 0.0] in x and y; fix: min is the "
        "lower-left corner, max the upper-right"
    ]


def test_a_start_far_outside_the_walls_is_refused(tmp_path):
    errors = _errors(tmp_path, GOOD.replace("start: [4.5, 1.0, 0.0]", "start: [104.5, 1.0, 0.0]"))
    assert errors == [
        "23:10: the robot's start (104.5, 1) is not inside the walls (x 0..6, y 0..4); fix: start the robot in a room"
    ]


def test_yaw_in_degrees_by_mistake_is_refused(tmp_path):
    errors = _errors(tmp_path, GOOD.replace("height: 0.45}", "height: 0.45, yaw: 90}"))
    assert errors == ["15:75: tables[1].yaw = 90 is more than a turn; fix: angles are radians in [-pi, pi]"]


def test_empty_walls_duplicate_objects_and_non_scalar_keys(tmp_path):
    lines = GOOD.replace("walls:\n", "walls: []\nold_walls:\n")
    errors = _errors(tmp_path, lines)
    assert any("walls is empty" in e for e in errors)
    errors = _errors(
        tmp_path,
        GOOD.replace(
            "at: [-0.25, 0.15]}",
            "at: [-0.25, 0.15], name: a}\n  - {kind: green_ball, on: table, at: [0.25, -0.15], name: a}",
        ),
    )
    assert any("two objects are named 'a'" in e for e in errors)
    errors = _errors(tmp_path, GOOD + "? [a, b]\n: 1\n")
    assert any("a key in the world must be a plain name, not a list" in e for e in errors)


def test_tree_files_folders_and_unreadable_files(tmp_path):
    tree = tmp_path / "t.yaml"
    tree.write_text("main_tree: Main\ntrees: {}\n")
    with pytest.raises(ValidationError, match="this is a tree file, not a world file"):
        load_world(tree)
    with pytest.raises(ValidationError, match="a world file is YAML, and this is XML"):
        xml = tmp_path / "t.xml"
        xml.write_text("<root/>")
        load_world(xml)
    folder = tmp_path / "folder.yaml"
    folder.mkdir()
    with pytest.raises(ValidationError, match="is a directory, not a world file"):
        load_world(folder)
    with pytest.raises(ValidationError, match=r"cannot be read \(.*\); check that it is a file"):
        load_world("/proc/self/mem")  # opens, and then every read fails


def test_a_plain_tag_on_a_value_it_cannot_hold_is_refused(tmp_path):
    # found by the fuzzer: '!!bool 0.0' made PyYAML's constructor raise KeyError
    errors = _errors(tmp_path, GOOD.replace("height: 0.45", "height: !!bool 0.45"))
    assert errors == ["15:64: tables[1].height: '0.45' is not a valid bool; fix: write a plain value"]
