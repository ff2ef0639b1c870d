"""The one in-memory tree model that XML (BehaviorTree.CPP v4) and YAML files load into.

The model is plain data: node type IDs, instance names, attribute values as strings (exactly
as a BehaviorTree.CPP XML attribute would hold them, ``{key}`` for blackboard references),
children, and where in which file each node was written, so that validation can point at
``file:line:column``. Loading from XML and from YAML gives equal models for the same tree
(locations are not part of equality).
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

_ENTITY = re.compile(r"&(?:#[0-9]+|#x[0-9a-fA-F]+|[A-Za-z_][\w.-]*);")

#: BehaviorTree.CPP's format version we read and write.
BTCPP_FORMAT = "4"

#: The attribute of a <SubTree> node that names the tree it includes.
SUBTREE_ID_ATTR = "ID"
#: The BehaviorTree.CPP v4 attribute that remaps every port of a subtree to the same name.
AUTOREMAP_ATTR = "_autoremap"


@dataclass(frozen=True)
class SourceLocation:
    """Where a node was written: file, 1-based line and column."""

    file: str
    line: int
    column: int = 1

    def __str__(self) -> str:
        return f"{self.file}:{self.line}:{self.column}"


@dataclass
class NodeModel:
    """One node of a tree.

    Attributes:
        id: the node type (``Sequence``, ``Explore``, ``SubTree``, ...).
        name: the instance name (BehaviorTree.CPP's ``name`` attribute); ``None`` when not given.
        params: every other attribute, port values and remappings, as strings in file order.
            For a ``SubTree`` node, ``params["ID"]`` names the included tree and the rest are
            its port remappings (and ``_autoremap``).
        children: child nodes in order.
        location: where the node was written (not compared).
        param_locations: where each attribute in ``params`` was written, by name (not compared;
            empty for nodes built in code). Validation points at these for port errors.
    """

    id: str
    name: str | None = None
    params: dict[str, str] = field(default_factory=dict)
    children: list[NodeModel] = field(default_factory=list)
    location: SourceLocation | None = field(default=None, compare=False, repr=False)
    param_locations: dict[str, SourceLocation] = field(default_factory=dict, compare=False, repr=False)
    #: where each attribute's value starts, and its text as written in the file (XML entities not
    #: decoded), so that an error inside a script can point at its exact line and column
    value_locations: dict[str, SourceLocation] = field(default_factory=dict, compare=False, repr=False)
    raw_values: dict[str, str] = field(default_factory=dict, compare=False, repr=False)
    #: the node's description (Groot2's ``_description``), kept through conversion
    description: str | None = field(default=None, compare=False, repr=False)
    #: comments written just before the node in an XML file (kept as YAML comments by conversion)
    comments: list[str] = field(default_factory=list, compare=False, repr=False)

    def value_location(self, name: str, offset: int = 0) -> SourceLocation | None:
        """Where character ``offset`` of attribute ``name``'s (decoded) value was written."""
        start = self.value_locations.get(name)
        if start is None:
            return self.param_locations.get(name, self.location)
        raw = self.raw_values.get(name)
        line, column = start.line, start.column
        if raw is None:
            return SourceLocation(start.file, line, column + offset)
        decoded = 0
        i = 0
        while i < len(raw) and decoded < offset:
            entity = _ENTITY.match(raw, i)  # an entity is one character of the value; a bare & is itself
            step = len(entity.group(0)) if entity else 1
            if raw[i] == "\n":
                line, column = line + 1, 1
            else:
                column += step
            i += step
            decoded += 1
        return SourceLocation(start.file, line, column)

    @property
    def is_subtree(self) -> bool:
        return self.id == "SubTree"

    @property
    def subtree_id(self) -> str | None:
        return self.params.get(SUBTREE_ID_ATTR) if self.is_subtree else None

    @property
    def label(self) -> str:
        """The name shown to people: the instance name, else the type."""
        return self.name or self.id

    def walk(self) -> Iterator[NodeModel]:
        """This node and all below it, depth first, in order."""
        yield self
        for child in self.children:
            yield from child.walk()

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"id": self.id}
        if self.name is not None:
            out["name"] = self.name
        if self.params:
            out["params"] = dict(self.params)
        if self.children:
            out["children"] = [c.to_dict() for c in self.children]
        return out


@dataclass
class TreePort:
    """A port a tree declares for itself (BehaviorTree.CPP's TreeNodesModel <SubTree> ports)."""

    name: str
    direction: str = "input"  # input | output | inout
    default: str | None = None
    description: str = ""


@dataclass
class TreeDefinition:
    """One ``<BehaviorTree ID=...>``: a single root node, and the ports it declares."""

    id: str
    root: NodeModel | None
    ports: list[TreePort] = field(default_factory=list)
    location: SourceLocation | None = field(default=None, compare=False, repr=False)
    #: written as ``<BehaviorTree>`` without an ID (BT.CPP names it ``BehaviorTree_N``, and so do we)
    anonymous: bool = field(default=False, compare=False, repr=False)
    #: the ``<include path>`` it came from (``None``: written in this file)
    origin: str | None = field(default=None, compare=False, repr=False)

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"id": self.id, "root": self.root.to_dict() if self.root else None}
        if self.ports:
            out["ports"] = [p.__dict__.copy() for p in self.ports]
        return out


@dataclass
class ModelPort:
    """A port as a file's own TreeNodesModel declares it (Groot2 writes these)."""

    name: str
    direction: str = "input"
    type: str | None = None
    default: str | None = None
    description: str = ""


@dataclass
class ModelEntry:
    """One ``<Action ID=...>`` (Condition, Control, Decorator) entry of a file's own TreeNodesModel."""

    id: str
    kind: str
    ports: list[ModelPort] = field(default_factory=list)
    description: str = ""
    location: SourceLocation | None = field(default=None, compare=False, repr=False)


@dataclass
class Include:
    """An ``<include path="..."/>`` of the file (or ``include:`` of a YAML file)."""

    path: str
    location: SourceLocation | None = field(default=None, compare=False, repr=False)


@dataclass
class TreeDocument:
    """A tree file: several trees, one of them the main tree.

    ``problems`` holds what a loader found that the model cannot represent (a duplicate
    BehaviorTree ID, a tree with several roots) when it was asked to load leniently; it holds
    :class:`capermoma_bt.framework.validate.Diagnostic` objects and validation reports them first.
    """

    trees: dict[str, TreeDefinition] = field(default_factory=dict)
    main_tree: str | None = None
    #: the file's own TreeNodesModel entries for node types (installed or not), kept through conversion
    node_models: list[ModelEntry] = field(default_factory=list, compare=False)
    #: the files it includes, in order (their trees are in ``trees`` with ``origin`` set)
    includes: list[Include] = field(default_factory=list)
    source: str | None = field(default=None, compare=False, repr=False)
    location: SourceLocation | None = field(default=None, compare=False, repr=False)
    problems: list[Any] = field(default_factory=list, compare=False, repr=False)

    @property
    def main(self) -> TreeDefinition:
        """The tree to execute: ``main_tree`` or, when there is only one, that one."""
        if self.main_tree is not None:
            return self.trees[self.main_tree]
        own = self.own_trees()
        if len(own) == 1:  # as BT.CPP: the only tree the file itself defines (its includes aside)
            return next(iter(own.values()))
        raise KeyError("no main tree: set main_tree_to_execute")

    def own_trees(self) -> dict[str, TreeDefinition]:
        """The trees written in this file (not those its includes brought)."""
        return {k: t for k, t in self.trees.items() if t.origin is None}

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "format": BTCPP_FORMAT,
            "main_tree": self.main_tree,
            "trees": [t.to_dict() for t in self.trees.values()],
        }
        if self.includes:
            out["includes"] = [i.path for i in self.includes]
        return out
