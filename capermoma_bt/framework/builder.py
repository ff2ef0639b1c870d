"""From the tree model to a py_trees tree: :func:`build_tree`.

The document is validated first (:func:`capermoma_bt.framework.validate.check`), so nothing ticks
before the whole file is known to be sound.

Blackboard scopes (BehaviorTree.CPP v4 remapping)
-------------------------------------------------
The tree's data live in one :class:`~capermoma_bt.framework.skill.TreeBlackboard` of absolute keys.
The main tree's scope is the root, ``/``. Every ``<SubTree>`` instance opens its own scope, named by
its node path (``/Root/Search/`` for a SubTree at path ``Root/Search``), so two instances of one
subtree never share keys. A key ``k`` used inside a scope resolves, once, at build time:

* ``<SubTree ID="G" target="{obj}"/>``: G's ``target`` is the parent scope's ``obj`` (resolved in
  the parent, so remappings chain through nested subtrees);
* ``<SubTree ID="G" target="box"/>`` (a literal): G's ``target`` is its own entry, seeded with the
  string ``"box"`` (converted to a port's type when read, as BT.CPP does);
* ``_autoremap="true"``: every key not remapped explicitly is the parent's same-named key, except
  keys starting with ``_`` (private, as in BT.CPP v4);
* otherwise the key is the scope's own (``/Root/Search/k``);
* ``{@k}`` always names the root's ``/k``; ``{=}`` is the key named like the port.

A port bound to ``{key}`` therefore holds an absolute key, and reading or writing it costs a dict
lookup. The scoping is ours, not py_trees' blackboard namespaces: py_trees' blackboard storage is
shared by every tree in a process (see :mod:`capermoma_bt.framework.skill`).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any, Iterator, Mapping

import py_trees
from py_trees.behaviour import Behaviour

from capermoma_bt.errors import UserError, ValidationError
from capermoma_bt.framework import nodes
from capermoma_bt.framework.catalog import NodeCatalog, NodeSpec, blackboard_ref, convert_literal
from capermoma_bt.framework.context import SkillContext
from capermoma_bt.framework.model import AUTOREMAP_ATTR, SUBTREE_ID_ATTR, NodeModel, TreeDocument
from capermoma_bt.framework.skill import (Binding, Constant, EventSink, KeyRef, Ports, Skill, SkillNode,
                                          TreeBlackboard)


@dataclass
class NodeInfo:
    """What the runner, the tick log and the view know about one node of a built tree."""

    path: str
    model: NodeModel
    tree_id: str
    kind: str  # Action | Condition | Control | Decorator | SubTree
    depth: int
    parent: str | None
    behaviour: Behaviour = field(repr=False)

    @property
    def node_id(self) -> str:
        return self.model.id

    @property
    def is_leaf(self) -> bool:
        return not self.behaviour.children

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"path": self.path, "id": self.model.id, "label": label_of(self.model),
                               "kind": self.kind, "depth": self.depth, "parent": self.parent,
                               "tree": self.tree_id}
        if self.model.location is not None:
            out["location"] = str(self.model.location)
        return out


@dataclass
class BuiltTree:
    """A py_trees tree built from a :class:`TreeDocument`, with the maps back to the model."""

    tree: py_trees.trees.BehaviourTree
    doc: TreeDocument
    blackboard: TreeBlackboard
    events: EventSink
    nodes: list[NodeInfo]
    by_behaviour: dict[Any, NodeInfo]  # behaviour.id (uuid) -> info

    @property
    def root(self) -> Behaviour:
        return self.tree.root

    def info(self, behaviour: Behaviour) -> NodeInfo:
        return self.by_behaviour[behaviour.id]

    def path_of(self, behaviour: Behaviour) -> str:
        return self.by_behaviour[behaviour.id].path

    def node(self, path: str) -> Behaviour:
        for info in self.nodes:
            if info.path == path:
                return info.behaviour
        raise KeyError(path)

    def skill_nodes(self) -> Iterator[tuple[NodeInfo, SkillNode]]:
        for info in self.nodes:
            if isinstance(info.behaviour, SkillNode):
                yield info, info.behaviour

    def statuses(self) -> dict[str, str]:
        return {info.path: info.behaviour.status.name for info in self.nodes}


def label_of(model: NodeModel) -> str:
    """The name people see: the instance name; for a SubTree, else the tree it includes; else the ID."""
    if model.name:
        return model.name
    if model.is_subtree and model.subtree_id:
        return model.subtree_id
    return model.id


class Scope:
    """Where keys of one tree instance live; see the module docstring."""

    def __init__(self, namespace: str, parent: "Scope | None" = None,
                 remap: Mapping[str, str] | None = None, autoremap: bool = False) -> None:
        self.namespace = namespace
        self.parent = parent
        self.remap = dict(remap or {})
        self.autoremap = autoremap

    def key(self, name: str) -> str:
        if name in self.remap:
            return self.remap[name]
        if self.autoremap and self.parent is not None and not name.startswith("_"):
            return self.parent.key(name)
        return self.namespace + name


def _where(model: NodeModel) -> str:
    return str(model.location) if model.location is not None else f"<{model.id}>"


_PATH_SAFE = re.compile(r"[^A-Za-z0-9_.\-\[\]/]")


def _run_validation(doc: TreeDocument, catalog: NodeCatalog) -> None:
    try:
        from capermoma_bt.framework.validate import check
    except ModuleNotFoundError as err:  # the validator is built separately; the builder checks what it needs
        if err.name != "capermoma_bt.framework.validate":
            raise
        return
    result = check(doc, catalog)
    problems = list(result) if isinstance(result, (list, tuple)) else list(getattr(result, "errors", []) or [])
    if problems:
        raise ValidationError([str(p) for p in problems])


class _Builder:
    def __init__(self, doc: TreeDocument, catalog: NodeCatalog, skills: Mapping[str, type[Skill]],
                 context: SkillContext, blackboard: TreeBlackboard, events: EventSink) -> None:
        self.doc, self.catalog, self.skills, self.context = doc, catalog, skills, context
        self.blackboard, self.events = blackboard, events
        self.infos: list[NodeInfo] = []
        self.stack: list[str] = []  # subtree IDs being expanded (recursion guard)

    # ---- helpers -----------------------------------------------------------------------------------
    def spec(self, model: NodeModel) -> NodeSpec:
        spec = self.catalog.get(model.id)
        if spec is None:
            raise UserError(f"unknown node '{model.id}'; run 'capermoma plugins list' to see the installed ones",
                            where=_where(model))
        n = len(model.children)
        if n < spec.min_children or (spec.max_children is not None and n > spec.max_children):
            raise UserError(f"'{model.id}' takes {spec.children_rule()}, has {n}", where=_where(model))
        return spec

    def binding(self, model: NodeModel, port: str, value: str, scope: Scope, spec: NodeSpec) -> Binding:
        port_spec = spec.ports[port]
        ref = blackboard_ref(value)
        if ref is not None:
            key, at_root = ref
            if key == "=":
                key = port
            return KeyRef("/" + key if at_root else scope.key(key))
        if port_spec.direction != "input":
            raise UserError(f"{port_spec.direction} port '{port}' of '{model.id}' needs a {{key}}, "
                            f"not the literal {value!r}", where=_where(model))
        try:
            return Constant(convert_literal(value, port_spec.type))
        except ValueError as err:
            raise UserError(f"port '{port}' of '{model.id}': {err}", where=_where(model)) from None

    def bindings(self, model: NodeModel, scope: Scope, spec: NodeSpec, skip: frozenset[str] = frozenset()
                 ) -> dict[str, Binding]:
        out: dict[str, Binding] = {}
        for port, value in model.params.items():
            if port in skip:
                continue
            if port not in spec.ports:
                known = ", ".join(spec.ports) or "none"
                raise UserError(f"'{model.id}' has no port '{port}' (ports: {known})", where=_where(model))
            out[port] = self.binding(model, port, value, scope, spec)
        return out

    @staticmethod
    def child_path(parent: str | None, label: str, index_label: str) -> str:
        label = _PATH_SAFE.sub("_", index_label)
        return f"{parent}/{label}" if parent else label

    # ---- building -------------------------------------------------------------------------------
    def build(self, model: NodeModel, scope: Scope, path: str, parent: str | None, depth: int,
              tree_id: str) -> Behaviour:
        spec = self.spec(model)
        label = label_of(model)
        info_index = len(self.infos)
        self.infos.append(None)  # type: ignore[arg-type] - placeholder keeps depth-first order

        if model.is_subtree:
            behaviour = self.build_subtree(model, scope, path, depth, spec)
            kind = "SubTree"
        elif model.id in self.skills:
            behaviour = self.build_skill(model, scope, path, spec)
            kind = spec.kind
        else:
            children = self.build_children(model, scope, path, depth, tree_id)
            behaviour = self.build_control(model, scope, path, spec, children)
            kind = spec.kind
        self.infos[info_index] = NodeInfo(path, model, tree_id, kind, depth, parent, behaviour)
        return behaviour

    def build_children(self, model: NodeModel, scope: Scope, path: str, depth: int, tree_id: str
                       ) -> list[Behaviour]:
        labels = [label_of(c) for c in model.children]
        seen: dict[str, int] = {}
        out = []
        for child, label in zip(model.children, labels):
            seen[label] = seen.get(label, 0) + 1
            shown = f"{label}[{seen[label]}]" if labels.count(label) > 1 else label
            out.append(self.build(child, scope, self.child_path(path, label, shown), path, depth + 1, tree_id))
        return out

    def build_skill(self, model: NodeModel, scope: Scope, path: str, spec: NodeSpec) -> Behaviour:
        cls = self.skills[model.id]
        ports = Ports(cls.all_ports(), self.bindings(model, scope, spec), self.blackboard, path)
        skill = cls()
        skill.bind(name=label_of(model), path=path, ports=ports, events=self.events, context=self.context)
        try:
            skill.setup(self.context)
        except UserError:
            raise
        except Exception as exc:  # noqa: BLE001 - a plugin bug or a missing service: one clear line
            raise UserError(f"skill '{model.id}' ({cls.__module__}.{cls.__qualname__}) failed to set up: "
                            f"{type(exc).__name__}: {exc}", where=_where(model)) from exc
        return SkillNode(label_of(model), skill, self.events)

    def build_control(self, model: NodeModel, scope: Scope, path: str, spec: NodeSpec,
                      children: list[Behaviour]) -> Behaviour:
        name = label_of(model)
        node_id = model.id
        if node_id == "SetBlackboard":
            target = model.params.get("output_key", "").strip()
            ref = blackboard_ref(target)
            key = ref[0] if ref else target
            if not key or key == "=":
                raise UserError("SetBlackboard needs output_key", where=_where(model))
            abs_key = "/" + key if (ref and ref[1]) else scope.key(key)
            raw = model.params.get("value", "")
            vref = blackboard_ref(raw)
            value: Binding = Constant(raw) if vref is None else \
                KeyRef("/" + vref[0] if vref[1] else scope.key(vref[0]))
            return nodes.SetBlackboard(name, blackboard=self.blackboard, output_key=abs_key, value=value,
                                       path=path)
        params: dict[str, Any] = {}
        for port_name, binding in self.bindings(model, scope, spec).items():
            params[port_name] = binding.value if isinstance(binding, Constant) else binding
        for port_name, port in spec.ports.items():
            if port_name not in params and port.default is not None:
                params[port_name] = port.default
            if port_name not in params and port.required:
                raise UserError(f"'{node_id}' needs port '{port_name}'", where=_where(model))
        try:
            if node_id in nodes.COMPOSITES:
                cls = nodes.COMPOSITES[node_id]
                if node_id in ("Parallel", "RecoveryNode", "UtilitySelector"):
                    return cls(name, children, blackboard=self.blackboard, **params)
                return cls(name, children)
            if node_id in nodes.DECORATORS:
                cls = nodes.DECORATORS[node_id]
                extra: dict[str, Any] = {}
                if params or node_id in ("RetryUntilSuccessful", "Repeat", "Timeout", "Delay"):
                    extra["blackboard"] = self.blackboard
                if node_id in ("Timeout", "Delay"):
                    extra["now"] = self.context.clock.now
                if node_id == "Timeout":
                    extra.update(events=self.events, path=path)
                return cls(name, children[0], **params, **extra)
            if node_id in nodes.LEAVES:
                return nodes.LEAVES[node_id](name)
        except ValueError as err:
            raise UserError(str(err), where=_where(model)) from None
        raise UserError(f"node '{node_id}' has a spec but no implementation in this framework; "
                        f"is its plugin installed?", where=_where(model))

    def build_subtree(self, model: NodeModel, scope: Scope, path: str, depth: int, spec: NodeSpec
                      ) -> Behaviour:
        tree_id = model.subtree_id or ""
        definition = self.doc.trees.get(tree_id)
        if definition is None or definition.root is None:
            known = ", ".join(self.doc.trees) or "none"
            raise UserError(f"SubTree '{tree_id}' is not defined in this file (trees: {known})", where=_where(model))
        if tree_id in self.stack:
            chain = " -> ".join([*self.stack, tree_id])
            raise UserError(f"SubTree '{tree_id}' includes itself ({chain})", where=_where(model))
        autoremap = False
        if AUTOREMAP_ATTR in model.params:
            try:
                autoremap = bool(convert_literal(model.params[AUTOREMAP_ATTR], bool))
            except ValueError as err:
                raise UserError(f"{AUTOREMAP_ATTR}: {err}", where=_where(model)) from None
        namespace = "/" + path + "/"
        remap: dict[str, str] = {}
        for key, value in model.params.items():
            if key in (SUBTREE_ID_ATTR, AUTOREMAP_ATTR):
                continue
            ref = blackboard_ref(value)
            if ref is not None:
                parent_key, at_root = ref
                if parent_key == "=":
                    parent_key = key
                remap[key] = "/" + parent_key if at_root else scope.key(parent_key)
            else:
                self.blackboard.set(namespace + key, value, record=False)
        for port in definition.ports:  # declared tree inputs with defaults
            if port.default is not None and port.name not in remap and not autoremap \
                    and namespace + port.name not in self.blackboard:
                self.blackboard.set(namespace + port.name, port.default, record=False)
        child_scope = Scope(namespace, scope, remap, autoremap)
        self.stack.append(tree_id)
        try:
            root = definition.root
            child = self.build(root, child_scope, self.child_path(path, label_of(root), label_of(root)),
                               path, depth + 1, tree_id)
        finally:
            self.stack.pop()
        return nodes.SubTreeNode(label_of(model), child, subtree_id=tree_id)


def build_tree(doc: TreeDocument, catalog: NodeCatalog, skills: Mapping[str, type[Skill]],
               context: SkillContext, *, validate: bool = True) -> BuiltTree:
    """Validate ``doc`` and build its main tree.

    Args:
        doc: the loaded tree file.
        catalog: every node type (``registry.load_catalog()`` or ``PluginSet.catalog()``).
        skills: node ID -> skill class (``PluginSet.skill_classes()``).
        context: handed to every skill's ``setup()``; Timeout and Delay read ``context.clock``.
        validate: run the validator first (only tests that build deliberately broken trees skip it).

    Raises:
        ValidationError / UserError: the file is unsound, or a skill failed to set up.
    """
    if validate:
        _run_validation(doc, catalog)
    try:
        main = doc.main
    except KeyError as err:
        raise UserError(f"{doc.source or '<tree>'}: {err.args[0]}") from None
    if main.root is None:
        raise UserError(f"tree '{main.id}' is empty", where=doc.source)
    blackboard = TreeBlackboard()
    events = EventSink()
    builder = _Builder(doc, catalog, skills, context, blackboard, events)
    builder.stack.append(main.id)
    root_scope = Scope("/")
    root = builder.build(main.root, root_scope, builder.child_path(None, label_of(main.root),
                                                                   label_of(main.root)),
                         None, 0, main.id)
    tree = py_trees.trees.BehaviourTree(root)
    by_behaviour = {info.behaviour.id: info for info in builder.infos}
    return BuiltTree(tree, doc, blackboard, events, builder.infos, by_behaviour)
