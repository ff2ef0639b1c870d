"""Tree files in BehaviorTree.CPP v4 XML: load into the tree model and write back.

Parsing goes through defusedxml, so entity declarations (billion laughs) and external entities
are refused, and records the line and column of every element and attribute. What the loader
accepts (docs/tree-files.md has the whole reference)::

    <root BTCPP_format="4" main_tree_to_execute="Main">
      <BehaviorTree ID="Main">
        <Sequence name="pick">
          <Explore target_label="{target}"/>            <!-- or <Action ID="Explore" .../> -->
          <SubTree ID="Grasp" target="{target}"/>        <!-- or _autoremap="true" -->
        </Sequence>
      </BehaviorTree>
      <include path="more_trees.xml"/>                   <!-- relative to this file -->
      <TreeNodesModel> ... </TreeNodesModel>             <!-- kept: tree ports and node models -->
    </root>

Groot2's editor attributes (``_uid``, ``_fullpath``, ...) are dropped, except ``_description``
(kept as the node's description); ``_autoremap`` and BT.CPP's pre/post conditions (``_skipIf``, ...)
are kept. A ``<BehaviorTree>`` without an ID is named ``BehaviorTree_0`` (as BT.CPP names it) and
written back without one. ``<include>`` elements are recorded here and resolved by
:func:`capermoma_bt.framework.treefile.load_tree`, which knows where the file is.
"""

from __future__ import annotations

import os
import re
import xml.sax
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, overload

import defusedxml.sax
from defusedxml.common import DefusedXmlException, EntitiesForbidden, ExternalReferenceForbidden

from capermoma_bt.errors import InputError
from capermoma_bt.framework.model import (
    BTCPP_FORMAT,
    Include,
    ModelEntry,
    ModelPort,
    NodeModel,
    SourceLocation,
    TreeDefinition,
    TreeDocument,
    TreePort,
)
from capermoma_bt.framework.tree_common import (
    EXPLICIT_KIND_TAGS,
    MAX_TREE_DEPTH,
    add_tree,
    fail,
    finish,
    input_failure,
    keeps_attribute,
    read_source,
    several_roots,
)
from capermoma_bt.input_files import check_xml_encoding, gc_paused

if TYPE_CHECKING:
    from xml.sax.xmlreader import AttributesImpl, Locator

_PORT_TAGS = {"input_port": "input", "output_port": "output", "inout_port": "inout"}
_MODEL_KINDS = ("Action", "Condition", "Control", "Decorator")
#: The ID BehaviorTree.CPP gives the N-th ``<BehaviorTree>`` written without one.
ANONYMOUS_TREE = "BehaviorTree_{}"
_COMMENT = re.compile(r"<!--(.*?)-->", re.S)
#: The XML tag of each port direction (``input`` -> ``input_port``).
DIRECTION_TAGS = {v: k for k, v in _PORT_TAGS.items()}
_ATTRIBUTE = re.compile(r"""\s*([^\s=/>]+)\s*=\s*(?:"([^"]*)"|'([^']*)')""")
_START_TAG = re.compile(r"<[^\s/>]+")
_REST_IS_BLANK = re.compile(r"\s*$")
#: The deepest element nesting read: a tree's nodes plus <root>, <BehaviorTree> and some slack.
MAX_XML_DEPTH = MAX_TREE_DEPTH + 4


@dataclass
class _Element:
    """A parsed XML element with where it starts; attributes in file order."""

    tag: str
    attrs: dict[str, str]
    location: SourceLocation
    attr_locations: dict[str, SourceLocation]
    children: list[_Element] = field(default_factory=list)
    #: where each attribute's value starts, and its raw (undecoded) text, for errors inside scripts
    value_locations: dict[str, SourceLocation] = field(default_factory=dict)
    raw_values: dict[str, str] = field(default_factory=dict)
    text: list[str] = field(default_factory=list)


class _Builder(xml.sax.ContentHandler):
    """SAX handler that builds ``_Element``s with line/column (1-based) of each element and attribute."""

    def __init__(self, text: str, source: str) -> None:
        super().__init__()
        self._lines = text.splitlines(keepends=True)
        self._source = source
        self._stack: list[_Element] = []
        self.root: _Element | None = None
        self.locator: Locator | None = None

    def setDocumentLocator(self, locator: Locator) -> None:  # noqa: N802 (SAX API)
        self.locator = locator

    def here(self) -> SourceLocation:
        assert self.locator is not None
        return SourceLocation(
            self._source, self.locator.getLineNumber() or 0, (self.locator.getColumnNumber() or 0) + 1
        )

    def _attribute_locations(
        self, start: SourceLocation, names: Iterable[str], values: dict[str, tuple[SourceLocation, str]] | None = None
    ) -> dict[str, SourceLocation]:
        """Find each attribute in the start tag's text (expat reports only where the element starts);
        ``values`` receives where each value starts and its raw text (single-line values only)."""
        wanted = set(names)
        found: dict[str, SourceLocation] = {}
        line_no, col = start.line, start.column - 1
        # Skip "<tag"; attributes may continue over several lines.
        first = self._lines[line_no - 1] if line_no - 1 < len(self._lines) else ""
        match = _START_TAG.match(first, col)
        pos = match.end() if match else col + 1
        while wanted and line_no - 1 < len(self._lines):
            line = self._lines[line_no - 1]
            while True:
                m = _ATTRIBUTE.match(line, pos)
                if not m:
                    break
                if m.group(1) in wanted:
                    found[m.group(1)] = SourceLocation(self._source, line_no, m.start(1) + 1)
                    wanted.discard(m.group(1))
                    if values is not None:
                        group = 2 if m.group(2) is not None else 3
                        values[m.group(1)] = (SourceLocation(self._source, line_no, m.start(group) + 1), m.group(group))
                pos = m.end()
            if not _REST_IS_BLANK.match(line, pos):
                break  # the end of the start tag (or text we do not follow)
            line_no, pos = line_no + 1, 0
        return found

    def startElement(self, name: str, attrs: AttributesImpl) -> None:  # noqa: N802 (SAX API)
        location = self.here()
        if len(self._stack) >= MAX_XML_DEPTH:
            raise fail(
                location,
                f"elements nest more than {MAX_XML_DEPTH} levels deep",
                f"a tree may nest {MAX_TREE_DEPTH} nodes deep; flatten it",
            )
        values = dict(attrs.items())
        value_places: dict[str, tuple[SourceLocation, str]] = {}
        element = _Element(
            name,
            values,
            location,
            self._attribute_locations(location, values, value_places),
            value_locations={k: v[0] for k, v in value_places.items()},
            raw_values={k: v[1] for k, v in value_places.items()},
        )
        if self._stack:
            self._stack[-1].children.append(element)
        else:
            self.root = element
        self._stack.append(element)

    def endElement(self, name: str) -> None:  # noqa: N802 (SAX API)
        self._stack.pop()

    def characters(self, content: str) -> None:
        if self._stack:
            self._stack[-1].text.append(content)


def _entity_declaration(text: str, source: str, name: str | None) -> SourceLocation | None:
    """Where ``<!ENTITY name`` is declared (expat reports a place inside the declaration)."""
    match = re.search(r"<!ENTITY\s+(?:%\s*)?" + re.escape(name or "") + r"(?![\w.:-])", text)
    if not match:
        return None
    line = text.count("\n", 0, match.start()) + 1
    return SourceLocation(source, line, match.start() - (text.rfind("\n", 0, match.start()) + 1) + 1)


def _doctype(text: str, source: str) -> SourceLocation | None:
    match = re.search(r"<!DOCTYPE", text)
    if not match:
        return None
    line = text.count("\n", 0, match.start()) + 1
    return SourceLocation(source, line, match.start() - (text.rfind("\n", 0, match.start()) + 1) + 1)


def _parse(text: str, source: str) -> _Element:
    try:
        check_xml_encoding(text, source)
    except InputError as err:
        raise input_failure(err) from None
    builder = _Builder(text, source)
    try:
        defusedxml.sax.parseString(
            text.encode("utf-8"), builder, forbid_dtd=False, forbid_entities=True, forbid_external=True
        )
    except xml.sax.SAXParseException as err:
        where: SourceLocation | None = SourceLocation(
            source, err.getLineNumber() or 0, (err.getColumnNumber() or 0) + 1
        )
        raise fail(where, f"malformed XML: {err.getMessage()}", "fix the XML syntax there") from None
    except EntitiesForbidden as err:
        where = _entity_declaration(text, source, err.name) or (builder.here() if builder.locator else None)
        raise fail(
            where,
            f"XML entity declarations are refused ({type(err).__name__}: '{err.name}')",
            "remove the <!DOCTYPE>/<!ENTITY> block; tree files need no entities",
            file=source,
        ) from None
    except ExternalReferenceForbidden as err:
        target = err.sysid or err.pubid or ""
        raise fail(
            _doctype(text, source) or (builder.here() if builder.locator else None),
            f"the XML refers to an external document '{target}', which is refused",
            "remove the <!DOCTYPE ... SYSTEM/PUBLIC ...> line; tree files need no DTD",
            file=source,
        ) from None
    except DefusedXmlException as err:
        raise fail(
            _doctype(text, source), f"refused unsafe XML ({type(err).__name__})", "remove the DOCTYPE", file=source
        ) from None
    if builder.root is None:  # pragma: no cover - expat reports "no element found" first
        raise fail(None, "no XML element", 'a tree file starts with <root BTCPP_format="4">', file=source)
    return builder.root


_BARE_AMPERSAND = re.compile(r"&(?!(?:#[0-9]+|#x[0-9a-fA-F]+|[A-Za-z_][\w.-]*);)")
_QUOTED = re.compile(r"<!--.*?-->|\"[^\"]*\"|'[^']*'", re.S)


def _escape_bare_ampersands(text: str) -> tuple[str, dict[int, list[int]]]:
    """``&`` that starts no entity, inside attribute values, as ``&amp;``: BehaviorTree.CPP's parser
    (tinyxml2) accepts scripts written ``a && b`` in attributes, and so does this loader.

    Returns the text and, by 1-based line, the 1-based columns (in the original text) of each ``&``
    escaped, so that locations can be moved back to where the user wrote them.
    """
    if "&" not in text:
        return text, {}
    moved: dict[int, list[int]] = {}

    def fix(match: re.Match[str]) -> str:
        chunk = match.group(0)
        if chunk.startswith("<!--") or not _BARE_AMPERSAND.search(chunk):
            return chunk
        for amp in _BARE_AMPERSAND.finditer(chunk):
            at = match.start() + amp.start()
            line = text.count("\n", 0, at) + 1
            moved.setdefault(line, []).append(at - (text.rfind("\n", 0, at) + 1) + 1)
        return _BARE_AMPERSAND.sub("&amp;", chunk)

    return _QUOTED.sub(fix, text), moved


def _restore_columns(doc: TreeDocument, moved: dict[int, list[int]], original: str) -> None:
    """Move every location of ``doc`` back over the ``&amp;`` inserted by :func:`_escape_bare_ampersands`."""

    @overload
    def back(loc: SourceLocation) -> SourceLocation: ...
    @overload
    def back(loc: None) -> None: ...
    def back(loc: SourceLocation | None) -> SourceLocation | None:
        if loc is None or loc.line not in moved:
            return loc
        column, shift = loc.column, 0
        for original in moved[loc.line]:
            if original + shift < column:
                shift += 4
        return SourceLocation(loc.file, loc.line, column - shift)

    lines = original.splitlines()
    for tree in doc.trees.values():
        for node in tree.root.walk() if tree.root else ():
            node.location = back(node.location)
            node.param_locations = {k: back(v) for k, v in node.param_locations.items()}
            node.value_locations = {k: back(v) for k, v in node.value_locations.items()}
            for key, start in node.value_locations.items():
                if start is not None and start.line in moved and start.line <= len(lines):
                    line = lines[start.line - 1]
                    quote = line[start.column - 2] if start.column >= 2 else '"'
                    end = line.find(quote, start.column - 1)
                    node.raw_values[key] = line[start.column - 1 : end if end >= 0 else None]


def _looks_like_text(value: str | os.PathLike[str]) -> bool:
    return isinstance(value, str) and (value.lstrip().startswith("<") or "\n" in value or not value.strip())


def load_xml(path_or_text: str | os.PathLike[str], source: str | None = None, *, strict: bool = True) -> TreeDocument:
    """Load a BehaviorTree.CPP v4 XML tree file (or XML text) into the tree model.

    Args:
        path_or_text: a path, or the XML itself (a string starting with ``<``).
        source: the file name to report in messages (default: the path, or ``<string>``).
        strict: raise on problems the model cannot hold (a duplicate BehaviorTree ID, a tree with
            several roots); when False they are recorded in ``doc.problems`` and validation reports them.

    Raises:
        TreeFileError: unreadable file, malformed XML, refused entities, wrong structure; one line
            with file:line:column.
        ValidationError: ``strict`` and a duplicate ID or several roots.
    """
    text, name = read_source(path_or_text, source, _looks_like_text(path_or_text))
    with gc_paused():
        return _load(text, name, strict)


def _load(text: str, name: str, strict: bool) -> TreeDocument:
    original = text
    text, moved = _escape_bare_ampersands(text)
    root = _parse(text, name)
    if root.tag != "root":
        raise fail(
            root.location,
            f"the top element is <{root.tag}>, not <root>",
            f'a BehaviorTree.CPP v4 file starts with <root BTCPP_format="{BTCPP_FORMAT}">',
        )
    fmt = root.attrs.get("BTCPP_format")
    if fmt is not None and fmt.strip() != BTCPP_FORMAT:
        raise fail(
            root.attr_locations.get("BTCPP_format", root.location),
            f'BTCPP_format="{fmt}" is not supported; capermoma_bt reads version {BTCPP_FORMAT}',
            "convert the file to v4 (Groot2 does this when it opens and saves it)",
        )
    doc = TreeDocument(main_tree=root.attrs.get("main_tree_to_execute"), source=name, location=root.location)
    declared_ports: dict[str, list[TreePort]] = {}
    comments = _comments(text)
    anonymous = 0
    for element in root.children:
        if element.tag == "BehaviorTree":
            tree = _tree(element, doc, comments, anonymous)
            anonymous += tree.anonymous
            add_tree(doc, tree)
        elif element.tag == "TreeNodesModel":
            declared_ports.update(_tree_ports(element))
            doc.node_models.extend(_node_models(element))
        elif element.tag == "include":
            doc.includes.append(_include(element))
        else:
            raise fail(
                element.location,
                f"unexpected <{element.tag}> under <root>",
                "only <BehaviorTree ID=...>, <include path=...> and <TreeNodesModel> belong there",
            )
    for tree_id, ports in declared_ports.items():
        if tree_id in doc.trees:
            doc.trees[tree_id].ports = ports
    if moved:
        _restore_columns(doc, moved, original)
    return finish(doc, strict)


def _comments(text: str) -> list[tuple[int, str]]:
    """``(line where the comment ends, its text)`` of every XML comment, in order."""
    return [(text.count("\n", 0, m.end()) + 1, " ".join(m.group(1).split())) for m in _COMMENT.finditer(text)]


def _include(element: _Element) -> Include:
    path = element.attrs.get("path", "").strip()
    if "ros_pkg" in element.attrs:
        raise fail(
            element.attr_locations.get("ros_pkg", element.location),
            "<include ros_pkg=...> needs ROS to find the package",
            "write the file's path relative to this file",
        )
    if not path:
        raise fail(element.location, "<include> has no path", 'write <include path="other_trees.xml"/>')
    return Include(path, element.attr_locations.get("path", element.location))


def _tree(
    element: _Element, doc: TreeDocument, comments: list[tuple[int, str]] | None = None, anonymous: int = 0
) -> TreeDefinition:
    unnamed = not element.attrs.get("ID")
    # BT.CPP accepts a tree without ID: it is named BehaviorTree_0, BehaviorTree_1, ...
    tree_id = element.attrs.get("ID") or ANONYMOUS_TREE.format(anonymous)
    roots = [_node(child, comments) for child in element.children]
    if len(roots) > 1:
        several_roots(doc, tree_id, len(roots), roots[1].location)
    return TreeDefinition(id=tree_id, root=roots[0] if roots else None, location=element.location, anonymous=unnamed)


def _node_comments(element: _Element, comments: list[tuple[int, str]] | None) -> list[str]:
    """The comments that end on the lines just above the element (consumed, so each is kept once)."""
    if not comments:
        return []
    out = []
    while comments and comments[0][0] <= element.location.line:
        line, text = comments.pop(0)
        if text:
            out.append(text)
    return out


def _node(element: _Element, comments: list[tuple[int, str]] | None = None) -> NodeModel:
    attrs = dict(element.attrs)
    node_id = element.tag
    if element.tag in EXPLICIT_KIND_TAGS:
        node_id = attrs.pop("ID", "")
        if not node_id:
            raise fail(
                element.location,
                f"<{element.tag}> has no ID",
                f'write <{element.tag} ID="NodeType" .../> or simply <NodeType .../>',
            )
    name = attrs.pop("name", None)
    params = {k: v for k, v in attrs.items() if keeps_attribute(k)}
    notes = _node_comments(element, comments)
    return NodeModel(
        id=node_id,
        name=name,
        params=params,
        children=[_node(c, comments) for c in element.children],
        comments=notes,
        location=element.location,
        param_locations={k: element.attr_locations.get(k, element.location) for k in params},
        value_locations={k: v for k, v in element.value_locations.items() if k in params},
        raw_values={k: v for k, v in element.raw_values.items() if k in params},
        description=attrs.get("_description"),
    )


def _tree_ports(model: _Element) -> dict[str, list[TreePort]]:
    """The port declarations of ``<SubTree ID=...>`` entries in a TreeNodesModel (others are ignored)."""
    out: dict[str, list[TreePort]] = {}
    for entry in model.children:
        if entry.tag != "SubTree" or not entry.attrs.get("ID"):
            continue
        ports = []
        for port in entry.children:
            if port.tag not in _PORT_TAGS:
                continue
            if not port.attrs.get("name"):
                raise fail(port.location, f"<{port.tag}> has no name", f'write <{port.tag} name="key"/>')
            ports.append(
                TreePort(
                    name=port.attrs["name"],
                    direction=_PORT_TAGS[port.tag],
                    default=port.attrs.get("default"),
                    description="".join(port.text).strip() or port.attrs.get("description", ""),
                )
            )
        out[entry.attrs["ID"]] = ports
    return out


def _node_models(model: _Element) -> list[ModelEntry]:
    """The file's own ``<Action ID=...>`` (Condition, Control, Decorator) entries, ports and all."""
    out = []
    for entry in model.children:
        if entry.tag not in _MODEL_KINDS or not entry.attrs.get("ID"):
            continue
        ports, description = [], ""
        for port in entry.children:
            if port.tag == "MetadataFields" or port.tag == "description":
                description = description or "".join(port.text).strip()
                continue
            if port.tag not in _PORT_TAGS or not port.attrs.get("name"):
                continue
            ports.append(
                ModelPort(
                    name=port.attrs["name"],
                    direction=_PORT_TAGS[port.tag],
                    type=port.attrs.get("type"),
                    default=port.attrs.get("default"),
                    description="".join(port.text).strip() or port.attrs.get("description", ""),
                )
            )
        out.append(
            ModelEntry(
                entry.attrs["ID"], entry.tag, ports, description or entry.attrs.get("description", ""), entry.location
            )
        )
    return out
