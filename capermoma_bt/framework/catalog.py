"""What node types exist and what ports they have: the catalogue validation and Groot2 export read.

The catalogue is built from the control nodes the framework ships and from every installed skill
plugin (see :mod:`capermoma_bt.framework.registry`). It is plain data, so that tree files can be
validated without building anything.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any, Callable, Iterable, Mapping

#: Node kinds, as BehaviorTree.CPP's TreeNodesModel names them.
KINDS = ("Action", "Condition", "Control", "Decorator", "SubTree")

_BLACKBOARD_REF = re.compile(r"^\{(@?)([A-Za-z_][A-Za-z0-9_./]*|=)\}$")


def blackboard_ref(value: str) -> tuple[str, bool] | None:
    """``"{key}"`` -> ``("key", False)``; ``"{@key}"`` -> ``("key", True)`` (root blackboard);
    ``"{=}"`` -> ``("=", False)`` (same name as the port); anything else -> ``None`` (a literal)."""
    match = _BLACKBOARD_REF.match(value.strip()) if isinstance(value, str) else None
    if not match:
        return None
    return match.group(2), bool(match.group(1))


def _to_bool(text: str) -> bool:
    lowered = text.strip().lower()
    if lowered in ("true", "1", "yes", "on"):
        return True
    if lowered in ("false", "0", "no", "off"):
        return False
    raise ValueError(f"{text!r} is not a boolean (use true or false)")


def _to_float_list(text: str) -> list[float]:
    parts = [p for p in re.split(r"[;,\s]+", text.strip()) if p]
    return [float(p) for p in parts]


def _to_str_list(text: str) -> list[str]:
    return [p.strip() for p in text.split(";") if p.strip()]


#: How a literal string in a tree file becomes a port value, by port type name.
CONVERTERS: dict[str, Callable[[str], Any]] = {
    "int": lambda s: int(s.strip()),
    "float": lambda s: float(s.strip()),
    "bool": _to_bool,
    "str": str,
    "list[float]": _to_float_list,
    "list[str]": _to_str_list,
}


def type_name(tp: Any) -> str:
    """A readable, stable name for a port type (``float``, ``list[float]``, ``Pose2D``)."""
    if isinstance(tp, str):
        return tp
    if tp is Any or tp is None:
        return "any"
    name = getattr(tp, "__name__", None)
    if name and not getattr(tp, "__args__", None):
        return name
    return str(tp).replace("typing.", "")


def convert_literal(text: str, tp: Any) -> Any:
    """Convert a literal from a tree file to the port's type; ``ValueError`` when it does not convert.

    Types without a literal form (poses, clouds) accept no literal: they must come from the
    blackboard, and a literal for them is an error.
    """
    name = type_name(tp)
    if name == "any":
        return text
    converter = CONVERTERS.get(name)
    if converter is None:
        raise ValueError(f"a {name} cannot be written as a literal; pass it through the blackboard as {{key}}")
    try:
        return converter(text)
    except ValueError as err:
        msg = str(err)
        if "is not" in msg:
            raise
        raise ValueError(f"{text!r} is not a valid {name}") from None


@dataclass(frozen=True)
class PortSpec:
    """One declared port of a node type."""

    name: str
    direction: str = "input"  # input | output | inout
    type: Any = str
    default: Any = None
    required: bool = False
    description: str = ""

    @property
    def type_name(self) -> str:
        return type_name(self.type)

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, "direction": self.direction, "type": self.type_name,
                "default": None if self.default is None else repr_default(self.default),
                "required": self.required, "description": self.description}


def repr_default(value: Any) -> str:
    """A default as a tree-file literal (``true``, ``0.5``, ``1;2;3``)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (list, tuple)):
        return ";".join(repr_default(v) for v in value)
    return str(value)


@dataclass(frozen=True)
class NodeSpec:
    """A node type: its kind, how many children it takes, its ports, and where it comes from."""

    id: str
    kind: str  # one of KINDS
    ports: Mapping[str, PortSpec] = field(default_factory=dict)
    min_children: int = 0
    max_children: int | None = 0  # None: unbounded
    description: str = ""
    distribution: str = "capermoma-bt"
    version: str = ""

    def children_rule(self) -> str:
        if self.max_children == self.min_children:
            return f"exactly {self.min_children} child" + ("" if self.min_children == 1 else "ren")
        if self.max_children is None:
            return f"at least {self.min_children} child" + ("" if self.min_children == 1 else "ren")
        return f"{self.min_children} to {self.max_children} children"

    def to_dict(self) -> dict[str, Any]:
        return {"id": self.id, "kind": self.kind, "distribution": self.distribution, "version": self.version,
                "description": self.description, "min_children": self.min_children,
                "max_children": self.max_children, "ports": [p.to_dict() for p in self.ports.values()]}


class NodeCatalog(Mapping[str, NodeSpec]):
    """Node types by ID."""

    def __init__(self, specs: Iterable[NodeSpec] = ()) -> None:
        self._specs: dict[str, NodeSpec] = {}
        for spec in specs:
            self.add(spec)

    def add(self, spec: NodeSpec) -> None:
        self._specs[spec.id] = spec

    def __getitem__(self, key: str) -> NodeSpec:
        return self._specs[key]

    def __iter__(self):
        return iter(self._specs)

    def __len__(self) -> int:
        return len(self._specs)
