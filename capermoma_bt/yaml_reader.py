"""Reading a YAML node graph into a model: one reader, one error model, for tree files and world files.

:func:`capermoma_bt.input_files.compose_yaml` turns a file's text into PyYAML's node graph (with a
``start_mark`` on every node); a :class:`YamlReader` turns nodes into values. Every problem is an
:class:`~capermoma_bt.errors.InputError` at the node it is about (``file:line:col: what; what to
do``). The reader either raises the first one (tree files: the model cannot be built past it) or
collects them all (world files: every problem of the file in one run), see ``collect``.

What it refuses for every file, whatever the model: tags other than plain values (``!!python/...``,
``!custom``, ``!!binary``; so a file can never construct objects), a key twice in a mapping,
keys that are not plain names, control characters even when written as escapes (``"\\x01"``),
numbers of more than :data:`MAX_NUMBER_CHARS` characters, and numbers that are not finite or above
the caller's magnitude. Unknown keys get a "did you mean" (:func:`capermoma_bt.errors.close_match`).
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Iterator, Sequence
from dataclasses import KW_ONLY, dataclass, field
from typing import Any, cast

import yaml
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from capermoma_bt.errors import InputError, close_match, did_you_mean

TAG = "tag:yaml.org,2002:"
#: The tags of plain scalars (what YAML resolves unquoted text to); every other scalar tag is refused.
PLAIN_SCALAR_TAGS = frozenset(f"{TAG}{t}" for t in ("str", "int", "float", "bool", "null", "timestamp"))
_COLLECTION_TAGS: dict[type[Node], str] = {MappingNode: f"{TAG}map", SequenceNode: f"{TAG}seq"}
#: Digits a number may have: a longer one is a typo or an attack (int() of 10^6 digits takes seconds).
MAX_NUMBER_CHARS = 40
_TRUE = {"yes", "true", "on", "y"}
# What a value may not hold even when written as an escape ("\x01"): the characters that XML 1.0
# cannot hold, so that every tree that loads can be converted, and no name hides a control character.
_NOT_TEXT = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\ud800-\udfff\ufffe\uffff]")
_CONSTRUCTOR = yaml.constructor.SafeConstructor()  # builds plain scalars only (their tags are checked first)
#: A value that was reported as a problem (collecting readers go on after it).
BAD = object()


def is_null(node: Node | None) -> bool:
    """Whether ``node`` is YAML's null (``~``, ``null`` or nothing)."""
    return isinstance(node, ScalarNode) and node.tag == f"{TAG}null"


def shown(node: Node) -> str:
    """How a message names what a node holds: its text, or ``a list`` / ``a mapping``."""
    if isinstance(node, ScalarNode):
        return repr(node.value)
    return "a list" if isinstance(node, SequenceNode) else "a mapping"


@dataclass(eq=False)
class YamlReader:
    """Turns the nodes of one YAML file into values; every problem an :class:`InputError` at its node.

    Attributes:
        source: the file's name in messages.
        kind: what the file is, in hints (``"tree file"``, ``"world file"``).
        collect: collect problems in :attr:`problems` and go on (the methods then return ``None``
            or :data:`BAD` for what they reported); otherwise raise the first.
        fix: put before every hint (``"fix: "`` in world files).
        max_magnitude: the largest absolute value :meth:`number` accepts (a bigger one is a typo).
        problems: the problems collected so far.
    """

    source: str
    _: KW_ONLY
    kind: str
    collect: bool = False
    fix: str = ""
    max_magnitude: float = math.inf
    problems: list[InputError] = field(default_factory=list, init=False)

    # ------------------------------------------------------------------------------ problems
    def where(self, node: Node) -> str:
        """``file:line:col`` of ``node``."""
        mark = node.start_mark
        return f"{self.source}:{mark.line + 1}:{mark.column + 1}"

    def problem(self, node: Node | None, message: str, hint: str = "") -> InputError:
        """The :class:`InputError` for a problem at ``node`` (``None``: line 1, column 1)."""
        line, column = (node.start_mark.line + 1, node.start_mark.column + 1) if node is not None else (1, 1)
        return InputError(self.source, line, column, message, f"{self.fix}{hint}" if hint else "")

    def report(self, node: Node | None, message: str, hint: str = "") -> None:
        """Raise the problem, or (``collect``) keep it and return."""
        self.keep(self.problem(node, message, hint))

    def keep(self, err: InputError) -> None:
        """Raise ``err``, or (``collect``) add it to :attr:`problems` and return."""
        if not self.collect:
            raise err
        self.problems.append(err)

    # ------------------------------------------------------------------------------ shape
    def plain(self, node: Node, what: str = "") -> bool:
        """Whether ``node`` carries no refused tag; reports one that does."""
        if isinstance(node, ScalarNode):
            if node.tag in PLAIN_SCALAR_TAGS:
                return True
            hint = f"{self.kind}s hold plain values only (strings, numbers, true/false)"
        elif node.tag == _COLLECTION_TAGS[type(node)]:
            return True
        else:
            hint = f"{self.kind}s hold plain mappings and lists only"
        prefix = f"{what}: " if what else ""
        self.report(node, f"{prefix}YAML tag '{node.tag.replace(TAG, '!!')}' is refused", hint)
        return False

    def mapping(self, node: Node, what: str, example: str = "") -> MappingNode | None:
        """``node`` if it is a plain mapping; else a problem (``write it as <example>``)."""
        if not self.plain(node):
            return None
        if not isinstance(node, MappingNode):
            self.report(
                node,
                f"{what} must be a mapping (key: value)",
                f"write it as {example}" if example else "check the indentation or the value",
            )
            return None
        return node

    def sequence(self, node: Node, what: str, hint: str = "write it as '- item' lines or [a, b]") -> list[Node] | None:
        """The items of ``node`` if it is a plain list; else a problem."""
        if not self.plain(node):
            return None
        if not isinstance(node, SequenceNode):
            self.report(node, f"{what} must be a list", hint)
            return None
        return list(node.value)

    def pairs(
        self, node: MappingNode, what: str, allowed: Sequence[str] = ()
    ) -> Iterator[tuple[str, ScalarNode, Node]]:
        """A mapping's (key, key node, value node); refuses keys that are no plain name, or twice there.

        With ``allowed``, an unknown key is a problem too (with a "did you mean").
        """
        seen: dict[str, Node] = {}
        for key_node, value_node in node.value:
            if not self.plain(key_node):
                continue
            if not isinstance(key_node, ScalarNode):
                self.report(
                    key_node,
                    f"a key in {what} must be a plain name, not {shown(key_node)}",
                    f"use one of {', '.join(allowed)}" if allowed else "write one name",
                )
                continue
            if is_null(key_node) or key_node.value == "":
                self.report(key_node, f"empty key in {what}", "give every entry a name")
                continue
            key = self.text(key_node, f"a key in {what}", as_written=True)
            if key is None:  # reported
                continue
            if key in seen:
                self.report(
                    key_node, f"'{key}' appears twice in {what} (first at {self.where(seen[key])})", "keep one of them"
                )
                continue
            seen[key] = key_node
            if allowed and key not in allowed:
                self.keep(self.unknown_key(key, key_node, allowed, what))
                continue
            yield key, key_node, value_node

    def fields(self, node: Node, what: str, required: Sequence[str], optional: Sequence[str]) -> dict[str, Node] | None:
        """A mapping of known keys as {key: value node}; unknown and missing keys are problems."""
        mapping = self.mapping(node, what)
        if mapping is None:
            return None
        allowed = tuple(dict.fromkeys([*required, *optional]))
        out = {key: value for key, _, value in self.pairs(mapping, what, allowed)}
        for key in required:
            if key not in out:
                self.report(node, f"{what} is missing '{key}'", f"add '{key}:'")
        return out

    def unknown_key(self, key: str, key_node: Node, allowed: Sequence[str], what: str) -> InputError:
        """The problem of ``key`` unknown in ``what``, with the closest allowed key."""
        guess = close_match(key, allowed)
        hint = (f"did you mean '{guess}'? " if guess else "") + f"{what} takes: {', '.join(allowed)}"
        return self.problem(key_node, f"unknown key '{key}' in {what}", hint)

    # ------------------------------------------------------------------------------ values
    def text(self, node: Node, what: str, *, as_written: bool = False) -> str | None:
        """A scalar as the text it was written as (``None`` for null).

        Booleans become ``true``/``false`` (``yes``, ``on``, ... are booleans in YAML 1.1) unless
        ``as_written``: keys are names (a port or key ``on`` stays ``on``).
        """
        if not self.plain(node):
            return None
        if not isinstance(node, ScalarNode):
            self.report(node, f"{what} must be a single value, not {shown(node)}", "write one value")
            return None
        if is_null(node):
            return None
        if node.tag == f"{TAG}bool" and not as_written:
            return "true" if node.value.lower() in _TRUE else "false"
        bad = _NOT_TEXT.search(node.value)
        if bad:
            self.report(
                node,
                f"{what} holds the control character U+{ord(bad.group()):04X}",
                f"{self.kind}s hold printable text; remove it",
            )
            return None
        return str(node.value)

    def value(self, node: Node, what: str) -> Any:
        """A scalar's value as YAML types it (a collection is returned as it is), or :data:`BAD`."""
        if not isinstance(node, ScalarNode):
            return node
        if not self.plain(node, what):
            return BAD
        if node.tag in (f"{TAG}int", f"{TAG}float") and len(node.value) > MAX_NUMBER_CHARS:
            self.report(node, f"{what} is a number of {len(node.value)} characters", "give a real value")
            return BAD
        try:
            return _CONSTRUCTOR.yaml_constructors[node.tag](_CONSTRUCTOR, node)
        except (ValueError, OverflowError, KeyError, TypeError, IndexError, yaml.YAMLError):
            self.report(
                node, f"{what}: {node.value!r} is not a valid {node.tag.replace(TAG, '')}", "write a plain value"
            )
            return BAD

    def number(
        self, node: Node, what: str, lo: float | None = None, hi: float | None = None, positive: bool = False
    ) -> float | None:
        """A finite number of at most ``max_magnitude``, > 0 when ``positive``, within [lo, hi]."""
        value = self.value(node, what)
        if value is BAD:
            return None
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.report(node, f"{what} must be a number, not {shown(node)}", "write e.g. 0.5")
            return None
        value = float(value) if abs(value) <= self.max_magnitude else math.inf
        if not math.isfinite(value):
            text = node.value if len(node.value) <= MAX_NUMBER_CHARS else node.value[:MAX_NUMBER_CHARS] + "..."
            self.report(
                node,
                f"{what} = {text} is not a finite number of at most {self.max_magnitude:g}",
                "give a real value (metres, kg, radians)",
            )
            return None
        if positive and value <= 0.0:
            self.report(node, f"{what} must be > 0, not {value:g}", "give a positive value")
            return None
        if (lo is not None and value < lo) or (hi is not None and value > hi):
            self.report(node, f"{what} = {value:g} is outside [{lo:g}, {hi:g}]", "choose a value in range")
            return None
        return value

    def integer(self, node: Node, what: str) -> int | None:
        return cast(
            "int | None",
            self._typed(node, what, lambda v: isinstance(v, int) and not isinstance(v, bool), "an integer"),
        )

    def boolean(self, node: Node, what: str) -> bool | None:
        return cast("bool | None", self._typed(node, what, lambda v: isinstance(v, bool), "true or false"))

    def _typed(self, node: Node, what: str, accept: Callable[[Any], bool], want: str) -> Any:
        value = self.value(node, what)
        if value is BAD:
            return None
        if not accept(value):
            self.report(node, f"{what} must be {want}, not {shown(node)}")
            return None
        return value

    def string(self, node: Node, what: str, choices: Sequence[str] | None = None) -> str | None:
        """A string (quoted or plain text that YAML reads as a string), one of ``choices`` if given."""
        if not isinstance(node, ScalarNode) or node.tag != f"{TAG}str":
            if self.plain(node, what):
                self.report(node, f"{what} must be a string, not {shown(node)}")
            return None
        text = self.text(node, what)
        if text is None:
            return None
        if choices is not None and text not in choices:
            self.report(node, f"{what} '{text}' is not known", did_you_mean(text, choices))
            return None
        return text

    def vector(self, node: Node, what: str, n: int | Sequence[int], positive: bool = False) -> tuple[float, ...] | None:
        """A list of ``n`` (or any count in ``n``) numbers."""
        counts = (n,) if isinstance(n, int) else tuple(n)
        items = self.sequence(node, what)
        if items is None:
            return None
        if len(items) not in counts:
            want = " or ".join(str(c) for c in counts)
            self.report(
                node, f"{what} must have {want} numbers, not {len(items)}", f"write [{', '.join(['0'] * counts[0])}]"
            )
            return None
        values = [self.number(item, f"{what}[{i}]", positive=positive) for i, item in enumerate(items)]
        if any(v is None for v in values):
            return None
        return tuple(values)  # type: ignore[arg-type]
