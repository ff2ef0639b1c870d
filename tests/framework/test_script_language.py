"""The scripting language (BehaviorTree.CPP v4's): values, operators, precedence, assignment, errors."""

from __future__ import annotations

import pytest

from capermoma_bt.framework.script import DictEnv, ScriptError, ScriptRuntimeError, compile_script, truthy


def run(text: str, values: dict | None = None, enums: dict | None = None):
    env = DictEnv(dict(values or {}))
    return compile_script(text, enums=enums).run(env), env.values


@pytest.mark.parametrize(
    ("text", "value"),
    [
        ("1 + 2 * 3", 7),
        ("(1 + 2) * 3", 9),
        ("7 / 2", 3.5),
        ("-2 * -3", 6),
        ("10 - 2 - 3", 5),
        ("0x10 + 1", 17),
        ("1e3", 1000.0),
        (".5 + .25", 0.75),
        ("6 & 3", 2),
        ("6 | 3", 7),
        ("6 ^ 3", 5),
        ("~0", -1),
        ("(1 + 1) | 4", 6),
        ("3 > 2", True),
        ("2 >= 3", False),
        ("1 < 2 < 3", True),
        ("3 > 2 > 2", False),
        ("0.1 + 0.2 == 0.3", True),
        ("1 != 2", True),
        ("'abc' == 'abc'", True),
        ("'a' < 'b'", True),
        ("'5' == 5", True),
        ("true && false", False),
        ("true || false", True),
        ("!false", True),
        ("!true || false && true", False),  # || and && are one level, left to right, as in BT.CPP
        ("1 > 2 ? 'yes' : 'no'", "no"),
        ("'x' .. 1 .. true", "x1true"),
        ("'a' + 'b'", "ab"),
        ("RED + 1", 2),
        ("GREEN == 2", True),
    ],
)
def test_expressions(text, value):
    assert run(text, enums={"RED": 1, "GREEN": 2})[0] == value


def test_assignments_create_update_and_read_entries():
    value, bb = run("a := 1; a += 4; a *= 2; a -= 1; a /= 3; s := 'x'; s += 'y'; b := a > 2", {})
    assert bb == {"a": 3.0, "s": "xy", "b": True} and value is True
    assert run("n = n + 1", {"n": 41})[1]["n"] == 42
    assert run("@root := 1")[1] == {"root": 1}


def test_assigning_an_entry_that_does_not_exist_needs_colon_equals():
    with pytest.raises(ScriptRuntimeError, match=r"'ghost' does not exist yet; create it with 'ghost := \.\.\.'"):
        run("ghost = 1")
    with pytest.raises(ScriptRuntimeError, match="'ghost' does not exist"):
        run("ghost + 1")


@pytest.mark.parametrize(
    ("text", "message", "offset"),
    [
        ("1 +", "expected a value, found the end of the script", 3),
        ("a := (1", "expected ')', found the end of the script", 7),
        ("1 + 2 & 3", "math and bitwise operators do not mix without parentheses", 6),
        ("'open", "unterminated string (opened with ')", 0),
        ("3 = 4", "the left side of '=' must be a blackboard entry", 0),
        ("a b", "expected ';' or the end of the script, found 'b'", 2),
        ("a := b := 1", "assignments do not chain; write one per statement", 7),
        ("x # y", "unexpected character '#'", 2),
        ("RED := 3", "'RED' is an enum value and cannot be assigned", 0),
        ("", "the script is empty", 0),
        ("12abc", "malformed number '12a'", 0),
    ],
)
def test_syntax_errors_say_what_and_where(text, message, offset):
    with pytest.raises(ScriptError) as info:
        compile_script(text, enums={"RED": 1})
    assert (info.value.message, info.value.offset) == (message, offset)


def test_runtime_type_errors():
    with pytest.raises(ScriptRuntimeError, match="not a number"):
        run("'a' * 2")
    with pytest.raises(ScriptRuntimeError, match="needs integers"):
        run("1.5 & 1")
    with pytest.raises(ScriptRuntimeError, match="division by zero"):
        run("1 / 0")


def test_truth_and_writes():
    assert truthy("true") and not truthy("0") and truthy("text") and not truthy(0.0)
    assert compile_script("a := 1; @b = 2; c").writes() == [("a", False), ("b", True)]
