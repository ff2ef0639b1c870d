"""``capermoma reachability``: build and inspect the HSR's reachability map."""

from __future__ import annotations

import argparse
import sys
import zipfile
from pathlib import Path

from capermoma_bt import cli_args
from capermoma_bt.errors import UserError
from capermoma_bt.lazy_modules import lazy_module

# the map's module stands on pinocchio (building) and numpy's file format: imported when the command runs
store = lazy_module("capermoma_bt.reachability.store", cache=False)
reachability_map = lazy_module("capermoma_bt.reachability.reachability_map", cache=False)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``reachability`` command group."""
    sub = cli_args.add_command_group(
        subparsers, "reachability", metavar="SUBCOMMAND", help="build or inspect the arm's reachability map"
    )
    build = sub.add_parser("build", help="sample the arm with pinocchio and save the (inverse) reachability map")
    build.add_argument(
        "--samples",
        type=cli_args.number(minimum=1, maximum=10**9, integer=True),
        default=None,
        help="joint-space samples (default 1500000)",
    )
    build.add_argument("--seed", type=cli_args.seed, default=0, help="random seed (default 0)")
    build.add_argument(
        "--out",
        type=Path,
        default=None,
        help="output .npz (default: the cache, ~/.cache/capermoma_bt/hsrb_reachability_<hash>.npz)",
    )
    build.set_defaults(func=_build)
    info = sub.add_parser("info", help="print a map's size and build information")
    info.add_argument("path", type=Path, nargs="?", default=None, help="map .npz (default: the default map)")
    info.set_defaults(func=_info)


def _build(args: argparse.Namespace) -> int:
    samples = store.DEFAULT_SAMPLES if args.samples is None else args.samples
    if samples < 1000:
        raise UserError(f"--samples {samples}: too few for a useful map; use at least 1000 (default 1500000)")
    out = args.out or store.cached_map_path()
    if out.suffix != ".npz":
        raise UserError(f"--out {out}: the map is written as .npz; give a path ending in .npz")
    cli_args.check_out_file(out, "--out")
    try:
        rmap = store.build_and_save(out, samples, args.seed, show_progress=True)
    except OSError as err:
        raise UserError(f"--out {out}: cannot write ({err.strerror}); choose a writable path") from err
    size = out.stat().st_size / 1e6
    print(f"wrote {out}: {rmap.num_cells} cells from {samples} samples in {rmap.meta['seconds']} s ({size:.1f} MB)")
    return 0


def _info(args: argparse.Namespace) -> int:
    if args.path is None:
        rmap = store.default_map(show_progress=True)
        where = "default map"
    else:
        if not args.path.exists():
            raise UserError(f"{args.path}: no such file; build one with 'capermoma reachability build --out PATH'")
        if args.path.is_dir():
            raise UserError(f"{args.path}: is a folder; name a reachability map (.npz)")
        try:
            rmap = reachability_map.ReachabilityMap.load(args.path)
        except (ValueError, OSError, KeyError, EOFError, IndexError, TypeError, zipfile.BadZipFile) as err:
            raise UserError(f"{args.path}: not a reachability map ({err}); rebuild it") from err
        where = str(args.path)
    g = rmap.grid
    print(f"{where}: {rmap.num_cells} cells, grid {g.shape} at {g.resolution} m from {g.origin}", file=sys.stdout)
    for key, value in sorted(rmap.meta.items()):
        print(f"  {key}: {value}")
    return 0
