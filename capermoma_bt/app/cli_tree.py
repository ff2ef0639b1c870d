"""``capermoma tree ...``: validate, convert, show and export tree files."""

from __future__ import annotations

import argparse
import json
import sys
import warnings

from capermoma_bt import cli_args
from capermoma_bt.app.cli_plugins import print_plugin_warnings
from capermoma_bt.errors import UserError
from capermoma_bt.framework.catalog import NodeCatalog
from capermoma_bt.framework.catalog_cache import tool_catalog
from capermoma_bt.framework.display import render_text, to_json, write_graph
from capermoma_bt.framework.entry_points import PluginLoadWarning
from capermoma_bt.framework.groot import exported_specs, tree_nodes_model_xml
from capermoma_bt.framework.tree_common import TreeFileError
from capermoma_bt.framework.treefile import convert, load_tree, tree_format, write_text_atomic
from capermoma_bt.framework.validate import validate


def _catalog() -> NodeCatalog:
    """Every node type there is: the plugin registry's catalogue (built-in nodes and installed plugin
    nodes), from the catalogue cache when it is fresh (:mod:`capermoma_bt.framework.catalog_cache`);
    plugin warnings (a clash, a plugin that fails to import) are printed as one line each."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", PluginLoadWarning)
        catalog = tool_catalog().catalog
    print_plugin_warnings(caught)
    return catalog


def register(subparsers: argparse._SubParsersAction) -> None:
    """validate, convert, show and export tree files

    Tree files: BehaviorTree.CPP v4 XML or YAML (docs/tree-files.md).
    """
    sub = cli_args.add_command_group(subparsers, "tree", metavar="SUBCOMMAND", **cli_args.doc_help(register))

    p = sub.add_parser("validate", help="check a tree file against the installed nodes (exit 0 sound, 2 not)")
    p.add_argument("file", metavar="FILE", help="a .xml or .yaml tree file")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument(
        "--external-key",
        metavar="KEY",
        action="append",
        default=[],
        help="a root blackboard key the runner sets before the first tick (repeatable)",
    )
    p.add_argument(
        "--set",
        metavar="KEY=VALUE",
        action="append",
        default=[],
        dest="set_entries",
        help="as 'capermoma run --set': an entry set before the first tick, checked against its readers",
    )
    _main_tree_arg(p)
    p.set_defaults(func=_validate)

    p = sub.add_parser("convert", help="convert a tree file between XML and YAML (formats by extension)")
    p.add_argument("src", metavar="A", help="the tree file to read (.xml/.yaml/.yml)")
    p.add_argument("dst", metavar="B", help="the tree file to write (.xml/.yaml/.yml)")
    _main_tree_arg(p, "the main tree the written file names")
    p.set_defaults(func=_convert)

    p = sub.add_parser("show", help="show a tree as text, as the model's JSON, or as a graph")
    p.add_argument("file", metavar="FILE", help="a .xml or .yaml tree file")
    group = p.add_mutually_exclusive_group()
    group.add_argument("--json", action="store_true", help="print the tree model as JSON")
    group.add_argument("--dot", metavar="OUT", help="write a graph: OUT.svg, OUT.png or OUT.pdf (drawn), OUT.dot")
    _main_tree_arg(p)
    p.set_defaults(func=_show)

    p = sub.add_parser("export-groot", help="write the TreeNodesModel of every installed node for Groot2")
    p.add_argument("out", metavar="OUT.xml", help="the file to write")
    p.set_defaults(func=_export_groot)


def external_entries(pairs: list[str]) -> dict[str, str]:
    """``--set KEY=VALUE`` pairs as a dict; a malformed one is a :class:`UserError`."""
    out: dict[str, str] = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        key = key.strip().lstrip("@/")
        if not sep or not key or not key.replace("_", "a").replace(".", "a").replace("/", "a").isalnum():
            raise UserError(f"--set {pair!r}: write KEY=VALUE, e.g. --set target_label=apple")
        out[key] = value
    return out


def _main_tree_arg(parser: argparse.ArgumentParser, what: str = "the BehaviorTree to execute") -> None:
    parser.add_argument(
        "--main-tree",
        metavar="NAME",
        default=None,
        help=f"{what} (default: the file's main_tree_to_execute, or its only tree)",
    )


def _validate(args: argparse.Namespace) -> int:
    try:
        doc = load_tree(args.file, strict=False, main_tree=args.main_tree)
        diagnostics = validate(doc, _catalog(), args.external_key, external_entries(args.set_entries))
    except TreeFileError as err:
        diagnostics = [err.diagnostic]
    if args.json:
        print(
            json.dumps(
                {"file": args.file, "ok": not diagnostics, "diagnostics": [d.to_dict() for d in diagnostics]}, indent=2
            )
        )
    else:
        for diagnostic in diagnostics:
            print(diagnostic)
        if diagnostics:
            count = len(diagnostics)
            print(f"{args.file}: {count} problem{'s' if count != 1 else ''}; the tree is not sound", file=sys.stderr)
        else:
            nodes = sum(len(list(t.root.walk())) for t in doc.trees.values() if t.root)
            print(f"{args.file}: sound ({len(doc.trees)} tree{'s' if len(doc.trees) != 1 else ''}, {nodes} nodes)")
    return 2 if diagnostics else 0


def _convert(args: argparse.Namespace) -> int:
    tree_format(args.dst)
    cli_args.check_out_file(args.dst, "B")
    doc = convert(args.src, args.dst, _catalog(), main_tree=args.main_tree)
    print(f"wrote {args.dst} ({len(doc.trees)} tree{'s' if len(doc.trees) != 1 else ''})")
    return 0


def _show(args: argparse.Namespace) -> int:
    doc = load_tree(args.file, main_tree=args.main_tree)
    if args.json:
        sys.stdout.write(to_json(doc))
    elif args.dot:
        cli_args.check_out_file(args.dot, "--dot")
        write_graph(doc, args.dot, _catalog())
        print(f"wrote {args.dot}")
    else:
        sys.stdout.write(render_text(doc, _catalog()))
    return 0


def _export_groot(args: argparse.Namespace) -> int:
    if not args.out.lower().endswith(".xml"):
        raise UserError(f"{args.out}: a Groot2 node model is an XML file; name it .xml")
    cli_args.check_out_file(args.out, "OUT.xml")
    catalog = _catalog()
    write_text_atomic(args.out, tree_nodes_model_xml(catalog))
    print(f"wrote {args.out} ({len(exported_specs(catalog))} node types for Groot2)")
    return 0
