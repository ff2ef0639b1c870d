"""``capermoma plugins list [--json] [--group G]``: what is installed."""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from typing import Any

from capermoma_bt import cli_args
from capermoma_bt.framework.catalog_cache import tool_catalog
from capermoma_bt.framework.entry_points import (
    DETECTORS_GROUP,
    ENUMS_GROUP,
    GRASP_SCORERS_GROUP,
    HOOKS_GROUP,
    NODES_GROUP,
    SKILLS_GROUP,
    PluginLoadWarning,
    load_group,
)
from capermoma_bt.lazy_modules import lazy_module

# only 'plugins list' draws tables: the tree commands, which import this module for its warnings, skip rich
rich_console = lazy_module("rich.console")
rich_table = lazy_module("rich.table")


def register(subparsers: argparse._SubParsersAction) -> None:
    sub = cli_args.add_command_group(
        subparsers, "plugins", metavar="ACTION", help="the installed plugins (node types, hooks, detectors, ...)"
    )
    lister = sub.add_parser("list", help="list installed plugins with distribution, version and ports")
    lister.add_argument("--json", action="store_true", help="machine-readable output")
    lister.add_argument(
        "--group",
        default=SKILLS_GROUP,
        help=f"default: every node type plugins provide (groups {SKILLS_GROUP} and {NODES_GROUP}: "
        f"skills, controls, decorators); also {HOOKS_GROUP}, {ENUMS_GROUP}, "
        f"{DETECTORS_GROUP}, {GRASP_SCORERS_GROUP}",
    )
    lister.add_argument(
        "--builtin",
        action="store_true",
        help="with the node types: also list the framework's own (BehaviorTree.CPP's built-in set)",
    )
    lister.set_defaults(func=cmd_list)


def print_plugin_warnings(caught: list[warnings.WarningMessage]) -> None:
    """Plugin load warnings as one line each on stderr (not Python's warning format)."""
    for item in caught:
        if issubclass(item.category, PluginLoadWarning):
            print(f"capermoma: warning: {item.message}", file=sys.stderr)
        else:
            warnings.showwarning(item.message, item.category, item.filename, item.lineno)


def _skill_rows(builtin: bool = False) -> list[dict[str, Any]]:
    """Every plugin node type (with ``builtin``: the framework's first), clashes last, from the
    catalogue cache when it is fresh (:mod:`capermoma_bt.framework.catalog_cache`)."""
    return tool_catalog().node_rows(builtin=builtin)


def cmd_list(args: argparse.Namespace) -> int:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", PluginLoadWarning)
        if args.group == SKILLS_GROUP:
            rows = _skill_rows(args.builtin)
        else:
            rows = [
                {"name": e.name, "distribution": e.distribution, "version": e.version, "object": e.value}
                for e in load_group(args.group).values()
            ]
    print_plugin_warnings(caught)
    if args.json:
        try:
            print(json.dumps({"group": args.group, "plugins": rows}, indent=2, default=str))
        except BrokenPipeError:  # `| head`: the reader has what it wanted
            pass
        return 0
    console = rich_console.Console(highlight=False, width=None if sys.stdout.isatty() else 140)
    if args.group == SKILLS_GROUP:
        table = rich_table.Table(title=f"node types ({SKILLS_GROUP}, {NODES_GROUP})", show_lines=True)
        table.caption = "every skill also has the input port budget_s (sim-time budget, s; 0: none)"
        for column in ("ID", "kind", "distribution", "version"):
            table.add_column(column, no_wrap=True)
        table.add_column("ports", no_wrap=True)
        table.add_column("description", ratio=1)
        for row in rows:
            ports = "\n".join(
                f"{'→' if p['direction'] == 'output' else '↔' if p['direction'] == 'inout' else '←'} "
                f"{p['name']}: {p['type']}"
                + (f" = {p['default']}" if p["default"] is not None else "")
                + (" (required)" if p["required"] else "")
                for p in row["ports"]
                if p["name"] != "budget_s"
            )
            table.add_row(row["id"], row["kind"], row["distribution"], row["version"], ports, row["description"])
    else:
        table = rich_table.Table(title=args.group)
        for column in ("name", "distribution", "version", "object"):
            table.add_column(column)
        for row in rows:
            table.add_row(row["name"], row["distribution"], row["version"], row["object"])
    console.print(table)
    if not rows:
        console.print(f"no plugins installed in {args.group}")
    return 0
