"""Tree files on disk: load by extension, save atomically, convert between XML and YAML."""

from __future__ import annotations

import os
import re
import tempfile
from pathlib import Path

from capermoma_bt.errors import UserError
from capermoma_bt.framework.catalog import NodeCatalog
from capermoma_bt.framework.model import TreeDocument
from capermoma_bt.framework.tree_common import EXPLICIT_KIND_TAGS, Diagnostic, TreeFileError, fail, finish
from capermoma_bt.framework.xml_dump import dump_xml
from capermoma_bt.framework.xml_io import load_xml
from capermoma_bt.framework.yaml_io import dump_yaml, load_yaml

#: Folders (``os.pathsep``-separated) an ``<include>`` may reach besides the including file's own folder.
INCLUDE_ROOTS_VAR = "CAPERMOMA_TREE_PATH"

#: File extensions we read and write, by format.
XML_SUFFIXES = (".xml",)
YAML_SUFFIXES = (".yaml", ".yml")


def tree_format(path: str | os.PathLike[str]) -> str:
    """``"xml"`` or ``"yaml"`` from the file name; :class:`UserError` for anything else."""
    suffix = Path(path).suffix.lower()
    if suffix in XML_SUFFIXES:
        return "xml"
    if suffix in YAML_SUFFIXES:
        return "yaml"
    raise fail(
        None,
        f"unknown tree file extension '{suffix or '(none)'}'",
        "name it .xml (BehaviorTree.CPP v4) or .yaml/.yml",
        file=str(path),
    )


def _load_one(path: Path, strict: bool) -> TreeDocument:
    return load_xml(path, strict=strict) if tree_format(path) == "xml" else load_yaml(path, strict=strict)


def _include_roots(top: Path, roots: list[Path] | None) -> list[Path]:
    found = [top.resolve().parent] + [Path(r).resolve() for r in (roots or [])]
    found += [Path(r).resolve() for r in os.environ.get(INCLUDE_ROOTS_VAR, "").split(os.pathsep) if r.strip()]
    return found


def _resolve_includes(
    doc: TreeDocument,
    path: Path,
    roots: list[Path],
    stack: list[Path],
    seen: set[Path],
    strict: bool,
    origin: str | None,
) -> None:
    """Load every file ``doc`` includes (relative to ``path``) and add its trees, recursively."""
    for include in doc.includes:
        where = include.location
        target = (path.parent / include.path).resolve()
        if not any(target == root or root in target.parents for root in roots):
            raise fail(
                where,
                f'<include path="{include.path}"> leaves the allowed folders',
                f"keep included trees under {roots[0]} (or add a folder to {INCLUDE_ROOTS_VAR})",
            )
        if target in stack:
            chain = " -> ".join(p.name for p in [*stack, target])
            raise fail(where, f"include cycle: {chain}", "a file cannot include itself, directly or through others")
        if not target.is_file():
            raise fail(
                where,
                f"included file '{include.path}' does not exist ({target})",
                "check the path; it is relative to the including file",
            )
        if target in seen:
            continue  # included twice (a diamond): its trees are in already
        seen.add(target)
        inner = _load_one(target, strict=False)
        _resolve_includes(inner, target, roots, [*stack, target], seen, strict, origin or include.path)
        for tree_id, tree in inner.trees.items():
            if tree_id in doc.trees:
                first = doc.trees[tree_id].location
                doc.problems.append(
                    Diagnostic(
                        tree.location,
                        f"BehaviorTree ID '{tree_id}' is defined twice (first at {first}), here through an include",
                        "rename one of them",
                        doc.source,
                    )
                )
                continue
            tree.origin = origin or include.path
            doc.trees[tree_id] = tree
        doc.problems.extend(inner.problems)
        doc.node_models.extend(m for m in inner.node_models if m.id not in {e.id for e in doc.node_models})


def load_tree(
    path: str | os.PathLike[str],
    *,
    strict: bool = True,
    main_tree: str | None = None,
    include_roots: list[Path] | None = None,
) -> TreeDocument:
    """Load a tree file, XML or YAML by its extension, with the files it includes.

    Args:
        path: the file.
        strict: raise on duplicate BehaviorTree IDs and trees with several roots (see
            :func:`capermoma_bt.framework.xml_io.load_xml`); False records them in ``doc.problems``.
        main_tree: the tree to execute instead of the file's own choice (BT.CPP's ``createTree(NAME)``;
            ``--main-tree NAME``); an unknown name is reported by validation, with a did-you-mean.
        include_roots: folders an ``<include>`` may reach besides the file's own folder (and those of
            ``CAPERMOMA_TREE_PATH``).

    Raises:
        UserError: unknown extension, missing or unreadable file, malformed content, an include
            that is missing, cyclic or outside the allowed folders (one line, file:line:column).
        ValidationError: ``strict`` and a problem the model cannot hold.
    """
    path = Path(path)
    doc = _load_one(path, strict=strict)
    if doc.includes:
        _resolve_includes(doc, path, _include_roots(path, include_roots), [path.resolve()], set(), strict, None)
        if strict and doc.problems:
            finish(doc, strict)
    if main_tree is not None:
        doc.main_tree = main_tree
    return doc


def dump_tree(doc: TreeDocument, fmt: str, catalog: NodeCatalog | None = None) -> str:
    """The document's text in ``fmt`` (``"xml"`` or ``"yaml"``)."""
    return dump_xml(doc, catalog) if fmt == "xml" else dump_yaml(doc)


def write_text_atomic(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file in the same folder and ``os.replace``,
    so that a reader never sees half a file and a failure leaves the old file as it was."""
    target = Path(path)
    folder = target.parent if str(target.parent) else Path(".")
    if not folder.is_dir():
        raise UserError(f"{target}: folder '{folder}' does not exist; create it first")
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=folder)
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as handle:
            handle.write(text)
            handle.flush()
            os.fsync(handle.fileno())
        if target.exists():
            os.chmod(tmp, target.stat().st_mode & 0o777)
        else:
            os.chmod(tmp, 0o644)
        os.replace(tmp, target)
    except OSError as err:
        Path(tmp).unlink(missing_ok=True)
        raise UserError(f"{target}: cannot write ({err.strerror or err}); check the folder's permissions") from None
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


# An XML 1.0 name (element or attribute): what a node type or a port name must be to be written as XML.
_XML_NAME = re.compile(
    "[:A-Z_a-z\u00c0-\u00d6\u00d8-\u00f6\u00f8-\u02ff\u0370-\u037d\u037f-\u1fff\u200c\u200d"
    "\u2070-\u218f\u2c00-\u2fef\u3001-\ud7ff\uf900-\ufdcf\ufdf0-\ufffd\U00010000-\U000effff]"
    "[-.0-9:A-Z_a-z\u00b7\u00c0-\u00d6\u00d8-\u00f6\u00f8-\u037d\u037f-\u1fff\u200c\u200d\u203f\u2040"
    "\u2070-\u218f\u2c00-\u2fef\u3001-\ud7ff\uf900-\ufdcf\ufdf0-\ufffd\U00010000-\U000effff]*"
)


def _not_xml(doc: TreeDocument) -> TreeFileError | None:
    """Why ``doc`` cannot be written as XML (a node type or attribute that is no XML name), at its place."""
    for tree in doc.trees.values():
        stack = [tree.root] if tree.root is not None else []
        while stack:
            node = stack.pop()
            if node.id in EXPLICIT_KIND_TAGS:
                return fail(
                    node.location,
                    f"node type '{node.id}' cannot be written as XML: BehaviorTree.CPP reads "
                    f"<{node.id} ID=...> as the node type in ID",
                    "name the node type itself",
                    file=doc.source,
                )
            if not _XML_NAME.fullmatch(node.id):
                return fail(
                    node.location,
                    f"node type {node.id!r} is not an XML element name",
                    "node types are names: letters, digits, '_', '-', '.', not starting with a digit",
                    file=doc.source,
                )
            for key in node.params:
                if not _XML_NAME.fullmatch(key):
                    return fail(
                        node.param_locations.get(key, node.location),
                        f"attribute {key!r} of '{node.id}' is not an XML attribute name",
                        "port names are names: letters, digits, '_', '-', '.', not starting with a digit",
                        file=doc.source,
                    )
            stack.extend(node.children)
    return None


def save_tree(doc: TreeDocument, path: str | os.PathLike[str], catalog: NodeCatalog | None = None) -> None:
    """Write ``doc`` to ``path`` in the format its extension names, atomically.

    The text is loaded back and compared with ``doc`` before anything is written, so a file is
    only ever replaced by one that holds the same tree; a tree the format cannot hold is an error
    that points at the place in ``doc``'s own file.

    Raises:
        UserError: the tree cannot be written in that format (nothing is written), or the file
            cannot be written.
    """
    fmt = tree_format(path)
    problem = _not_xml(doc) if fmt == "xml" else None
    if problem is not None:
        raise problem
    text = dump_tree(doc, fmt, catalog)
    own = TreeDocument(trees=doc.own_trees(), main_tree=doc.main_tree, includes=list(doc.includes))
    try:
        back = (load_xml if fmt == "xml" else load_yaml)(text, source=str(path), strict=False)
        same = back == own
        why = "it would load back as a different tree"
    except UserError as err:
        same, why = False, f"written, it would not load back ({err})"
    if not same:
        raise UserError(
            f"this tree cannot be written faithfully as {fmt.upper()}: {why}; nothing was written "
            f"(please report this with the file)",
            where=doc.source or None,
        )
    write_text_atomic(path, text)


def convert(
    src: str | os.PathLike[str],
    dst: str | os.PathLike[str],
    catalog: NodeCatalog | None = None,
    *,
    main_tree: str | None = None,
) -> TreeDocument:
    """Convert tree file ``src`` into ``dst`` (formats by extension); returns the tree.

    ``src`` is loaded strictly (a file with duplicate IDs is refused, not half-converted) and
    ``dst`` is written atomically; ``dst`` must not be ``src`` itself. What the file includes stays
    an include (of the same path: convert the included files too if their format should change);
    the file's own TreeNodesModel, node descriptions and comments are kept.
    """
    tree_format(dst)  # refuse a bad target before reading anything
    if Path(dst).exists() and Path(src).exists() and Path(dst).resolve() == Path(src).resolve():
        raise UserError(f"{dst}: is the file being converted; write the result to another file")
    doc = load_tree(src, main_tree=main_tree)
    for include in doc.includes:  # keep each include pointing at its file from where dst is written
        target = (Path(src).parent / include.path).resolve()
        include.path = Path(os.path.relpath(target, Path(dst).resolve().parent)).as_posix()
    save_tree(doc, dst, catalog)
    return doc
