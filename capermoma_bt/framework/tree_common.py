"""What the XML and YAML tree loaders share: diagnostics, file reading, attribute rules, tree assembly."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from capermoma_bt.errors import InputError, UserError, ValidationError
from capermoma_bt.framework.model import SourceLocation, TreeDefinition, TreeDocument
from capermoma_bt.input_files import check_text, read_text

#: BehaviorTree.CPP v4 pre/post conditions. They hold scripts (:mod:`capermoma_bt.framework.script`):
#: validation compiles them, the builder attaches them (:mod:`capermoma_bt.framework.prepost`).
SCRIPT_ATTRS: frozenset[str] = frozenset(
    {"_skipIf", "_failureIf", "_successIf", "_while", "_onSuccess", "_onFailure", "_onHalted", "_post"}
)

#: ``_``-prefixed attributes that carry meaning; every other one is an editor attribute (Groot2's
#: ``_uid``, ``_fullpath``, ``_description``, ...) and is dropped on load.
MEANINGFUL_UNDERSCORE_ATTRS: frozenset[str] = SCRIPT_ATTRS | {"_autoremap"}

#: How deep a tree may nest, counting the nodes of included SubTrees: real trees are 5-20 deep.
MAX_TREE_DEPTH = 100

#: Element names of BehaviorTree.CPP's explicit form ``<Action ID="Explore"/>``.
EXPLICIT_KIND_TAGS: frozenset[str] = frozenset({"Action", "Condition", "Control", "Decorator"})


def keeps_attribute(name: str) -> bool:
    """Whether a loader keeps attribute ``name`` in ``NodeModel.params`` (editor attributes are dropped)."""
    return not name.startswith("_") or name in MEANINGFUL_UNDERSCORE_ATTRS


@dataclass(frozen=True)
class Diagnostic:
    """One problem in a tree file: where, what is wrong, and what to do.

    ``str()`` gives ``file:line:col: message; hint``.
    """

    location: SourceLocation | None
    message: str
    hint: str = ""
    file: str | None = None  # used when there is no location

    def __str__(self) -> str:
        where = str(self.location) if self.location else (self.file or "<tree>")
        return f"{where}: {self.message}" + (f"; {self.hint}" if self.hint else "")

    def sort_key(self) -> tuple[str, int, int]:
        loc = self.location
        return (loc.file, loc.line, loc.column) if loc else (self.file or "", 0, 0)

    def to_dict(self) -> dict[str, Any]:
        loc = self.location
        return {
            "file": loc.file if loc else self.file,
            "line": loc.line if loc else None,
            "column": loc.column if loc else None,
            "message": self.message,
            "hint": self.hint,
        }


class TreeFileError(UserError):
    """A tree file that cannot be read or parsed at all; carries its :class:`Diagnostic`."""

    def __init__(self, diagnostic: Diagnostic) -> None:
        self.diagnostic = diagnostic
        super().__init__(str(diagnostic))


def fail(location: SourceLocation | None, message: str, hint: str = "", file: str | None = None) -> TreeFileError:
    """A :class:`TreeFileError` to raise."""
    return TreeFileError(Diagnostic(location, message, hint, file))


def input_failure(err: InputError) -> TreeFileError:
    """The :class:`TreeFileError` for an :class:`InputError` of the file-reading layer."""
    location = SourceLocation(err.file, err.line, err.column) if err.line > 0 else None
    return fail(location, err.message, err.hint, file=err.file)


def read_source(
    path_or_text: str | os.PathLike[str], source: str | None, is_text: bool, *, yaml_text: bool = False
) -> tuple[str, str]:
    """The text of a tree and the name to report it by.

    Args:
        path_or_text: a path, or the text itself when ``is_text``.
        source: the name to report instead of the path (or of ``<string>`` for text).
        is_text: whether ``path_or_text`` is the text.
        yaml_text: also refuse the characters YAML does not allow (see
            :func:`capermoma_bt.input_files.decode_text`).

    Raises:
        TreeFileError: the file is missing, unreadable, too big, not UTF-8 or holds control
            characters; with file:line:column where there is one.
    """
    name = source or ("<string>" if is_text else str(path_or_text))
    try:
        if is_text:
            return check_text(str(path_or_text), name, yaml_text=yaml_text), name
        return read_text(Path(path_or_text), name, "tree file", yaml_text=yaml_text), name
    except InputError as err:
        raise input_failure(err) from None


def check_depth(doc: TreeDocument) -> None:
    """Refuse a document whose trees nest deeper than :data:`MAX_TREE_DEPTH` nodes, SubTrees included.

    Everything after loading (validation, building, ticking, dumping) walks trees recursively;
    this bound keeps every walk far from Python's recursion limit. The walk here is iterative, and
    a SubTree cycle (which validation reports) is not followed round.

    Raises:
        TreeFileError: at the node that goes too deep.
    """
    local: dict[str, tuple[int, SourceLocation | None, list[tuple[int, str, SourceLocation | None]]]] = {}
    for tree_id, tree in doc.trees.items():
        deepest, where, refs = 0, tree.location, []
        stack = [(tree.root, 1)] if tree.root is not None else []
        while stack:
            node, depth = stack.pop()
            if depth > deepest:
                deepest, where = depth, node.location or where
            if depth > MAX_TREE_DEPTH:
                break
            if node.is_subtree and node.subtree_id in doc.trees:
                refs.append((depth, node.subtree_id, node.location))
            stack.extend((child, depth + 1) for child in node.children)
        local[tree_id] = (deepest, where, refs)
    # expanded depth of each tree: its own, or a SubTree's depth plus the included tree's
    expanded: dict[str, tuple[int, SourceLocation | None]] = {}
    for start in doc.trees:
        if start in expanded:
            continue
        on_path, stack2 = {start}, [(start, iter(local[start][2]))]
        while stack2:
            tree_id, refs_left = stack2[-1]
            ref = next(refs_left, None)
            if ref is None:
                stack2.pop()
                on_path.discard(tree_id)
                deepest, where, refs = local[tree_id]
                best = (deepest, where)
                for depth, sub, location in refs:
                    if sub in expanded and depth + expanded[sub][0] > best[0]:
                        best = (depth + expanded[sub][0], location)
                expanded[tree_id] = best
                if best[0] > MAX_TREE_DEPTH:
                    raise fail(
                        best[1],
                        f"tree '{tree_id}' nests {best[0]} nodes deep (SubTrees included), more than "
                        f"the {MAX_TREE_DEPTH} levels capermoma_bt supports",
                        "flatten it: a Sequence of steps nests far less than a chain of them",
                        file=doc.source,
                    )
                continue
            _, sub, _ = ref
            if sub not in expanded and sub not in on_path:  # a cycle is validation's to report
                on_path.add(sub)
                stack2.append((sub, iter(local[sub][2])))


def add_tree(doc: TreeDocument, tree: TreeDefinition) -> None:
    """Add ``tree`` to ``doc``; a second tree with the same ID is recorded in ``doc.problems``
    (the first one is kept) instead of silently replacing the first."""
    first = doc.trees.get(tree.id)
    if first is None:
        doc.trees[tree.id] = tree
        return
    where = f" (first defined at {first.location})" if first.location else ""
    doc.problems.append(
        Diagnostic(
            tree.location,
            f"BehaviorTree ID '{tree.id}' is defined twice{where}",
            "rename one of them; IDs must be unique within a file",
            doc.source,
        )
    )


def several_roots(doc: TreeDocument, tree_id: str, count: int, second: SourceLocation | None) -> None:
    """Record that a BehaviorTree has ``count`` > 1 root nodes (the first is kept)."""
    doc.problems.append(
        Diagnostic(
            second,
            f"BehaviorTree '{tree_id}' has {count} root nodes; a BehaviorTree holds exactly one",
            "wrap them in a Sequence (or another control node)",
            doc.source,
        )
    )


def finish(doc: TreeDocument, strict: bool) -> TreeDocument:
    """Check the nesting depth (:func:`check_depth`), then raise every recorded load problem as one
    :class:`ValidationError` when ``strict``."""
    check_depth(doc)
    if strict and doc.problems:
        problems = sorted(doc.problems, key=Diagnostic.sort_key)
        err = ValidationError([str(p) for p in problems])
        err.diagnostics = problems  # type: ignore[attr-defined]
        raise err
    return doc
