"""Reading files that people write (tree files, world files): bytes to text, text to a YAML node graph.

Both steps refuse bad input with one :class:`~capermoma_bt.errors.InputError` that names the file,
line and column, whatever the bytes: a missing or unreadable file, a folder, a file too big to be
one of ours, bytes that are not UTF-8 (UTF-16 without a byte-order mark included), NUL and other
control characters, YAML syntax errors, aliases, several documents, and nesting deeper than the
caller allows. YAML is composed iteratively from the parser's events (libyaml's when it is
installed), so no nesting depth can reach Python's recursion limit, and a 10 MB file takes about
a second. Nothing is constructed: the result is PyYAML's node graph (``MappingNode``,
``SequenceNode``, ``ScalarNode`` with their ``start_mark``), for the tree and world readers to
turn into their models with a location for every value.
"""

from __future__ import annotations

import contextlib
import gc
import os
import re
from collections.abc import Iterator
from pathlib import Path
from typing import cast

import yaml
from yaml.events import (
    AliasEvent,
    DocumentEndEvent,
    DocumentStartEvent,
    MappingEndEvent,
    MappingStartEvent,
    ScalarEvent,
    SequenceEndEvent,
    SequenceStartEvent,
    StreamEndEvent,
)
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from capermoma_bt.errors import InputError

_CParser: type[_LibyamlParser] | None
try:  # libyaml's parser: about ten times faster than the pure-Python one
    from yaml._yaml import CParser as _LibyamlParser

    _CParser = _LibyamlParser
except ImportError:  # pragma: no cover - PyYAML built without libyaml
    _CParser = None

#: The largest file we read: our trees and worlds are kilobytes; a 10 MB tree still loads in seconds.
MAX_FILE_BYTES = 64 * 1024 * 1024

# C0 controls other than tab, line feed and carriage return: neither XML 1.0 nor YAML allow them.
_C0 = re.compile(r"[\x00-\x08\x0b\x0c\x0e-\x1f]")
# What YAML 1.1 does not allow in a stream besides those: DEL, C1 controls other than NEL (U+0085),
# surrogates and the non-characters U+FFFE/U+FFFF.
_NOT_YAML = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\x7f-\x84\x86-\x9f\ud800-\udfff\ufffe\uffff]")
_XML_ENCODING = re.compile(r"""^\s*<\?xml[^>]*?\bencoding\s*=\s*["']([^"']*)["']""")
_UTF_BOMS = (
    (b"\xff\xfe\x00\x00", "UTF-32"),
    (b"\x00\x00\xfe\xff", "UTF-32"),
    (b"\xff\xfe", "UTF-16"),
    (b"\xfe\xff", "UTF-16"),
)


def line_col(text: str, index: int) -> tuple[int, int]:
    """1-based line and column of character ``index`` of ``text``."""
    line = text.count("\n", 0, index) + 1
    return line, index - (text.rfind("\n", 0, index) + 1) + 1


def char_name(char: str) -> str:
    """``U+0007`` for a character people cannot see."""
    return f"U+{ord(char):04X}"


def read_bytes(path: str | os.PathLike[str], name: str, what: str) -> bytes:
    """The bytes of ``path``; :class:`InputError` (``name: ...``) when it is no readable file of ours.

    Args:
        path: the file.
        name: how messages name it.
        what: what it should be, for messages (``"tree file"``, ``"world file"``).
    """
    p = Path(path)
    try:
        if p.is_dir():
            raise InputError(name, 0, 0, f"is a directory, not a {what}", f"name the {what} itself")
        size = p.stat().st_size
        if size > MAX_FILE_BYTES:
            raise InputError(
                name,
                0,
                0,
                f"is {size / 1e6:.0f} MB, far too big for a {what} (limit {MAX_FILE_BYTES // 2**20} MiB)",
                f"check that this is a {what}",
            )
        with p.open("rb") as handle:
            data = handle.read(MAX_FILE_BYTES + 1)
    except FileNotFoundError:
        raise InputError(name, 0, 0, "no such file", "check the path") from None
    except OSError as err:
        raise InputError(
            name, 0, 0, f"cannot be read ({err.strerror or err})", "check that it is a file and that you may read it"
        ) from None
    if len(data) > MAX_FILE_BYTES:  # it grew while we read it, or it is a device
        raise InputError(
            name,
            0,
            0,
            f"is more than {MAX_FILE_BYTES // 2**20} MiB, far too big for a {what}",
            f"check that this is a {what}",
        )
    return data


def decode_text(data: bytes, name: str, *, yaml_text: bool = False) -> str:
    """``data`` as text: UTF-8 (a UTF-8 byte-order mark is dropped), with no control characters.

    Args:
        data: the file's bytes.
        name: how messages name the file.
        yaml_text: also refuse what YAML does not allow (DEL, C1 controls other than U+0085, ...).

    Raises:
        InputError: UTF-16/32 (with or without byte-order mark), bytes that are not UTF-8, a NUL or
            other control character; with line and column.
    """
    for bom, encoding in _UTF_BOMS:
        if data.startswith(bom):
            raise InputError(name, 1, 1, f"is {encoding} text", "save it as UTF-8")
    if b"\x00" in data:
        at = data.index(b"\x00")
        if data.count(b"\x00") * 4 >= len(data):
            raise InputError(
                name,
                1,
                1,
                "holds NUL bytes between its characters: it looks like UTF-16 or UTF-32 text without a byte-order mark",
                "save it as UTF-8",
            )
        line = data.count(b"\n", 0, at) + 1
        column = at - (data.rfind(b"\n", 0, at) + 1) + 1
        raise InputError(
            name,
            line,
            column,
            "NUL byte (U+0000); the file is binary or damaged",
            "remove it, or check that this is a text file",
        )
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        line = data.count(b"\n", 0, err.start) + 1
        column = err.start - (data.rfind(b"\n", 0, err.start) + 1) + 1
        raise InputError(
            name, line, column, f"byte 0x{data[err.start]:02x} is not UTF-8 text", "save the file as UTF-8"
        ) from None
    return check_text(text, name, yaml_text=yaml_text)


def check_text(text: str, name: str, *, yaml_text: bool = False) -> str:
    """``text`` itself when it holds no control character (see :func:`decode_text`), else :class:`InputError`."""
    bad = (_NOT_YAML if yaml_text else _C0).search(text)
    if bad:
        line, column = line_col(text, bad.start())
        raise InputError(
            name,
            line,
            column,
            f"control character {char_name(bad.group())} in the text",
            "remove it (inside quotes, write it as an escape sequence if it is meant)",
        )
    return text


def read_text(path: str | os.PathLike[str], name: str, what: str, *, yaml_text: bool = False) -> str:
    """:func:`read_bytes` then :func:`decode_text`; :class:`InputError` for anything wrong."""
    return decode_text(read_bytes(path, name, what), name, yaml_text=yaml_text)


def check_xml_encoding(text: str, name: str) -> None:
    """Refuse an XML declaration that names an encoding other than UTF-8 (the text was read as UTF-8)."""
    match = _XML_ENCODING.match(text)
    if match and match.group(1).strip().lower() not in ("utf-8", "utf8", "us-ascii", "ascii"):
        line, column = line_col(text, match.start(1))
        raise InputError(
            name,
            line,
            column,
            f"the XML declaration names encoding '{match.group(1)}'",
            'save the file as UTF-8 and write encoding="UTF-8" (or drop the declaration)',
        )


@contextlib.contextmanager
def gc_paused() -> Iterator[None]:
    """Pause Python's cyclic garbage collector while a reader builds many small objects.

    A 10 MB file becomes a few hundred thousand nodes; with the collector on, it rescans all of
    them again and again as they pile up, which costs three quarters of the reading time.
    Nothing a reader builds is garbage until it returns.
    """
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            gc.enable()


# --------------------------------------------------------------------------------------------- YAML


class _PyParser(yaml.reader.Reader, yaml.scanner.Scanner, yaml.parser.Parser):
    """PyYAML's pure-Python event source (where libyaml is missing)."""

    def __init__(self, stream: str) -> None:
        yaml.reader.Reader.__init__(self, stream)
        yaml.scanner.Scanner.__init__(self)
        yaml.parser.Parser.__init__(self)


def _events(text: str):
    return _CParser(text) if _CParser is not None else _PyParser(text)


def _mark_error(name: str, err: yaml.YAMLError, text: str) -> InputError:
    if isinstance(err, yaml.MarkedYAMLError):
        mark = err.problem_mark or err.context_mark
        what = " ".join(p for p in (err.context, err.problem) if p)
        if mark is not None:
            return InputError(
                name, mark.line + 1, mark.column + 1, f"malformed YAML: {what}", "fix the YAML syntax there"
            )
        return InputError(name, 0, 0, f"malformed YAML: {what}", "fix the YAML syntax")
    if isinstance(err, yaml.reader.ReaderError):
        line, column = line_col(text, min(max(err.position, 0), len(text)))
        return InputError(
            name, line, column, f"malformed YAML: character {char_name(chr(err.character))}: {err.reason}", "remove it"
        )
    first = str(err).strip().splitlines()
    return InputError(name, 0, 0, f"malformed YAML: {first[0] if first else type(err).__name__}", "fix the YAML syntax")


def compose_yaml(text: str, name: str, *, max_depth: int, what: str = "file") -> Node | None:
    """The node graph of the single YAML document in ``text`` (``None`` for an empty stream).

    Args:
        text: the YAML (from :func:`decode_text`).
        name: how messages name the file.
        max_depth: the deepest nesting of mappings and lists allowed; deeper is an error at the
            collection that goes too deep.
        what: what the file is, for messages.

    Raises:
        InputError: malformed YAML, an alias (``*name``: a document built from aliases can grow
            exponentially), several documents, or nesting deeper than ``max_depth``.
    """
    parser = _events(text)
    resolver = yaml.resolver.Resolver()
    try:
        with gc_paused():
            return _compose(parser, resolver, name, max_depth, what)
    except yaml.YAMLError as err:
        raise _mark_error(name, err, text) from None
    except RecursionError:  # pragma: no cover - the composer is iterative; a last guard
        raise InputError(name, 0, 0, "nests too deeply", f"flatten the {what}") from None
    finally:
        dispose = getattr(parser, "dispose", None)
        if callable(dispose):
            dispose()


def _mark(mark: yaml.error.Mark | yaml._yaml.Mark | None) -> yaml.error.Mark | None:
    """An event's mark, typed as a node's: PyYAML's stubs admit only the pure-Python ``Mark`` on a node, but
    libyaml's parser puts its own ``Mark`` (the same fields: name, index, line, column) there."""
    return cast("yaml.error.Mark | None", mark)


def _where(name: str, event) -> tuple[str, int, int]:
    mark = event.start_mark
    return name, mark.line + 1, mark.column + 1


def _compose(parser, resolver: yaml.resolver.Resolver, name: str, max_depth: int, what: str) -> Node | None:
    parser.get_event()  # StreamStartEvent
    if parser.check_event(StreamEndEvent):
        parser.get_event()
        return None
    parser.get_event()  # DocumentStartEvent
    stack: list[Node] = []
    pending: list[Node | None] = []  # per open mapping: its key waiting for a value
    root: Node | None = None
    while True:
        event = parser.get_event()
        if isinstance(event, ScalarEvent):
            tag = event.tag
            if tag is None or tag == "!":
                tag = resolver.resolve(ScalarNode, event.value, event.implicit)
            node: Node = ScalarNode(tag, event.value, _mark(event.start_mark), _mark(event.end_mark), style=event.style)
        elif isinstance(event, (SequenceStartEvent, MappingStartEvent)):
            if len(stack) >= max_depth:
                raise InputError(
                    *_where(name, event),
                    f"mappings and lists nest more than {max_depth} levels deep",
                    f"a {what} is much flatter than that; check the file",
                )
            kind = SequenceNode if isinstance(event, SequenceStartEvent) else MappingNode
            tag = event.tag
            if tag is None or tag == "!":
                tag = resolver.resolve(kind, None, event.implicit)
            stack.append(kind(tag, [], _mark(event.start_mark), None, flow_style=event.flow_style))
            pending.append(None)
            continue
        elif isinstance(event, (SequenceEndEvent, MappingEndEvent)):
            node = stack.pop()
            pending.pop()
            node.end_mark = event.end_mark
        elif isinstance(event, AliasEvent):
            raise InputError(
                *_where(name, event),
                f"YAML alias '*{event.anchor}' is refused",
                f"write the value out; a {what} needs no aliases",
            )
        elif isinstance(event, DocumentEndEvent):
            break
        else:  # pragma: no cover - the parser's grammar allows nothing else here
            raise InputError(
                *_where(name, event), f"unexpected YAML event {type(event).__name__}", "fix the YAML syntax there"
            )
        if not stack:
            root = node
            continue
        parent = stack[-1]
        if isinstance(parent, SequenceNode):
            parent.value.append(node)
        elif pending[-1] is None:
            pending[-1] = node
        else:
            parent.value.append((pending[-1], node))
            pending[-1] = None
    if parser.check_event(DocumentStartEvent):
        event = parser.peek_event()
        raise InputError(
            *_where(name, event),
            "a second YAML document ('---') in the file",
            f"a {what} holds one document; remove the second",
        )
    parser.get_event()  # StreamEndEvent
    return root
