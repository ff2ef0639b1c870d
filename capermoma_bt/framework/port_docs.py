"""Ports declared in a node class's docstring: a ``Ports:`` section, one line a port.

A node type says what each port is once, where a reader looks for it: the class's docstring, in the
manner of Google-style ``Args:``. The section is the declaration: the class gets its ``ports`` from it
(:meth:`~capermoma_bt.framework.declaration.NodeDeclaration.__init_subclass__`)::

    class Approach(Skill):
        \"\"\"Drive to a goal around the target.

        Ports:
            target_point (in shared, optional): default: the tracker's estimate
            num_goals (in int = 10): goals sampled on the circle
            clearance (in float = 0.42): distance kept from the table's edge, metres (robot radius
                0.30 + inflation 0.10 + margin)
            approach_pose (out Pose2D): the goal reached
        \"\"\"

        shared_ports = (TARGET_POINT,)

An entry is ``name (DIRECTION TYPE[ = DEFAULT][, optional | required]): description``:

- ``DIRECTION``: ``in``, ``out`` or ``inout``.
- ``TYPE``: a type as the class's module names it (``float``, ``list[float]``, ``Pose2D``), one of
  the framework's port types (``Any``, ``BlackboardKey``, ``NodeStatusName``, ``ScriptCode``), or ``shared``: the port of that name among the class's ``shared_ports``
  (templates such as :class:`capermoma_bt.skilllib.ports.SharedPort`, which give the type and the
  meaning; the entry's description is this node's part of it, its role).
- ``DEFAULT``: a Python literal (``10``, ``0.5``, ``True``, ``"reachability"``).
- ``optional``: an input the tree file need not set though it has no default (the node copes);
  ``required``: one it must set though it has a default, or an ``inout`` it must bind.
- the description goes on over the lines indented deeper than the entry; they are joined by spaces.

Docstrings are the declaration, so a node module must not run under ``python -OO`` (which drops them).
"""

from __future__ import annotations

import ast
import builtins
import inspect
import re
import sys
from collections.abc import Mapping
from typing import Any, Protocol

from capermoma_bt.framework.catalog import BlackboardKey, NodeStatusName, PortSpec, ScriptCode
from capermoma_bt.framework.ports import InOutPort, InputPort, OutputPort

SECTION = "Ports:"
#: Types every ``Ports:`` section may name without importing them: the framework's own port types.
FRAMEWORK_TYPES: Mapping[str, Any] = {
    "Any": Any,
    "BlackboardKey": BlackboardKey,
    "NodeStatusName": NodeStatusName,
    "ScriptCode": ScriptCode,
}

_ENTRY = re.compile(
    r"^(?P<name>[A-Za-z_]\w*) \((?P<direction>in|out|inout) (?P<type>[^=,)]+?)"
    r"(?: = (?P<default>.+?))?(?:, (?P<flag>optional|required))?\):(?: (?P<text>.*))?$"
)
_FORM = "'name (in|out|inout TYPE[ = DEFAULT][, optional|required]): description'"


class PortTemplate(Protocol):
    """A port several node types share (name, type and meaning), declared by each with its own role."""

    name: str

    def input(self, role: str = "", *, required: bool = True, default: Any = None) -> PortSpec: ...

    def output(self, role: str = "") -> PortSpec: ...

    def inout(self, role: str = "", *, required: bool = False) -> PortSpec: ...


def _section(doc: str) -> list[str] | None:
    """The lines of the docstring's ``Ports:`` section (dedented one level), or ``None``."""
    lines = inspect.cleandoc(doc).splitlines()
    for i, line in enumerate(lines):
        if line.strip() != SECTION:
            continue
        indent = len(line) - len(line.lstrip())
        body: list[str] = []
        for item in lines[i + 1 :]:
            if item.strip() and len(item) - len(item.lstrip()) <= indent:
                break
            body.append(item)
        return body
    return None


def _entries(body: list[str], where: str) -> list[str]:
    """The section's entries, each one line (continuation lines joined by spaces)."""
    entries: list[str] = []
    first: int | None = None
    for line in body:
        if not line.strip():
            continue
        indent = len(line) - len(line.lstrip())
        if first is None:
            first = indent
        if indent == first:
            entries.append(line.strip())
        elif indent > first:
            entries[-1] += " " + line.strip()
        else:
            raise TypeError(f"{where}: Ports: line {line.strip()!r} is indented less than the first entry")
    return entries


def _resolve(expr: ast.expr, namespace: Mapping[str, Any], where: str) -> Any:
    """A type from its name in the module's namespace: ``Name`` or ``Generic[Name, ...]``."""
    if isinstance(expr, ast.Name):
        if expr.id in namespace:
            return namespace[expr.id]
        if expr.id in FRAMEWORK_TYPES:
            return FRAMEWORK_TYPES[expr.id]
        if hasattr(builtins, expr.id):
            return getattr(builtins, expr.id)
        raise TypeError(f"{where}: Ports: unknown type {expr.id!r}; import it in the node's module")
    if isinstance(expr, ast.Subscript):
        origin = _resolve(expr.value, namespace, where)
        items = expr.slice.elts if isinstance(expr.slice, ast.Tuple) else [expr.slice]
        return origin[tuple(_resolve(item, namespace, where) for item in items)]
    raise TypeError(f"{where}: Ports: {ast.unparse(expr)!r} is not a type name")


def _port(entry: str, namespace: Mapping[str, Any], shared: Mapping[str, PortTemplate], where: str) -> PortSpec:
    match = _ENTRY.match(entry)
    if match is None:
        raise TypeError(f"{where}: Ports: {entry!r} is not of the form {_FORM}")
    name, direction, type_text = match["name"], match["direction"], match["type"].strip()
    flag, text = match["flag"], match["text"] or ""
    try:
        default = None if match["default"] is None else ast.literal_eval(match["default"])
    except (ValueError, SyntaxError):
        raise TypeError(f"{where}: Ports: the default of {name!r} is not a Python literal") from None
    if type_text == "shared":
        template = shared.get(name)
        if template is None:
            raise TypeError(f"{where}: Ports: {name!r} is 'shared' but not among the class's shared_ports")
        if direction == "in":
            return template.input(text, required=flag != "optional", default=default)
        return template.output(text) if direction == "out" else template.inout(text, required=flag == "required")
    try:
        tp = _resolve(ast.parse(type_text, mode="eval").body, namespace, where)
    except SyntaxError:
        raise TypeError(f"{where}: Ports: {type_text!r} is not a type name") from None
    if direction == "in":
        required = None if flag is None else flag == "required"
        return InputPort(name, tp, default=default, description=text, required=required)
    if direction == "out":
        return OutputPort(name, tp, description=text)
    return InOutPort(name, tp, description=text, required=flag == "required")


def doc_ports(cls: type) -> tuple[PortSpec, ...] | None:
    """The ports the class's own docstring declares, in its order; ``None`` when it has no ``Ports:``.

    Raises:
        RuntimeError: under ``python -OO``, which drops every docstring.
        TypeError: an entry that does not parse, names an unknown type, or a shared port the class
            does not list in ``shared_ports``.
    """
    if sys.flags.optimize >= 2:
        raise RuntimeError(
            f"{cls.__module__}.{cls.__qualname__}: node ports are declared in docstrings, which python -OO "
            "drops; run without -OO (or PYTHONOPTIMIZE below 2)"
        )
    doc = cls.__dict__.get("__doc__")
    body = _section(doc) if isinstance(doc, str) else None
    if body is None:
        return None
    where = f"{cls.__module__}.{cls.__qualname__}"
    module = inspect.getmodule(cls)
    namespace = vars(module) if module is not None else {}
    shared = {t.name: t for t in getattr(cls, "shared_ports", ())}
    return tuple(_port(entry, namespace, shared, where) for entry in _entries(body, where))
