"""Tree files on disk: load by extension, save atomically, convert between XML and YAML."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from capermoma_bt.errors import UserError
from capermoma_bt.framework.catalog import NodeCatalog
from capermoma_bt.framework.model import TreeDocument
from capermoma_bt.framework.tree_common import fail
from capermoma_bt.framework.xml_io import dump_xml, load_xml
from capermoma_bt.framework.yaml_io import dump_yaml, load_yaml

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
    raise fail(None, f"unknown tree file extension '{suffix or '(none)'}'",
               "name it .xml (BehaviorTree.CPP v4) or .yaml/.yml", file=str(path))


def load_tree(path: str | os.PathLike[str], *, strict: bool = True) -> TreeDocument:
    """Load a tree file, XML or YAML by its extension.

    Args:
        path: the file.
        strict: raise on duplicate BehaviorTree IDs and trees with several roots (see
            :func:`capermoma_bt.framework.xml_io.load_xml`); False records them in ``doc.problems``.

    Raises:
        UserError: unknown extension, missing or unreadable file, malformed content (one line,
            file:line:column).
        ValidationError: ``strict`` and a problem the model cannot hold.
    """
    fmt = tree_format(path)
    if fmt == "xml":
        return load_xml(Path(path), strict=strict)
    return load_yaml(Path(path), strict=strict)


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


def save_tree(doc: TreeDocument, path: str | os.PathLike[str], catalog: NodeCatalog | None = None) -> None:
    """Write ``doc`` to ``path`` in the format its extension names, atomically.

    The text is loaded back and compared with ``doc`` before anything is written, so a file is
    only ever replaced by one that holds the same tree.
    """
    fmt = tree_format(path)
    text = dump_tree(doc, fmt, catalog)
    back = (load_xml if fmt == "xml" else load_yaml)(text, source=str(path), strict=False)
    if back != doc:  # pragma: no cover - a bug in a dumper, never bad input
        raise RuntimeError(f"internal error: the {fmt.upper()} written for {path} does not load back "
                           "into the same tree; nothing was written (please report this)")
    write_text_atomic(path, text)


def convert(src: str | os.PathLike[str], dst: str | os.PathLike[str],
            catalog: NodeCatalog | None = None) -> TreeDocument:
    """Convert tree file ``src`` into ``dst`` (formats by extension); returns the tree.

    ``src`` is loaded strictly (a file with duplicate IDs is refused, not half-converted) and
    ``dst`` is written atomically; ``dst`` must not be ``src`` itself.
    """
    tree_format(dst)  # refuse a bad target before reading anything
    if Path(dst).exists() and Path(src).exists() and Path(dst).resolve() == Path(src).resolve():
        raise UserError(f"{dst}: is the file being converted; write the result to another file")
    doc = load_tree(src)
    save_tree(doc, dst, catalog)
    return doc
