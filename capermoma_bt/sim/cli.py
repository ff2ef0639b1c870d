"""``capermoma world ...`` and ``capermoma robot urdf``: world files and the robot model."""

from __future__ import annotations

import argparse
from pathlib import Path

from capermoma_bt import cli_args
from capermoma_bt.errors import UserError, ValidationError
from capermoma_bt.sim.draw import draw_world
from capermoma_bt.sim.hsrb import urdf_path
from capermoma_bt.sim.layout import resolve_world
from capermoma_bt.sim.world_file import WORLDS_DIR, load_world, shipped_worlds
from capermoma_bt.sim.worldgen import GenOptions, generate, parse_rooms


def register(subparsers: argparse._SubParsersAction) -> None:
    wsub = cli_args.add_command_group(
        subparsers, "world", metavar="ACTION", help="check, draw and list simulation worlds"
    )
    check = wsub.add_parser("check", help="validate a world file (exit 0: fine, 2: errors, one line each)")
    check.add_argument("file", help="a world YAML file or a shipped name (scenario2)")
    check.set_defaults(func=_check)
    show = wsub.add_parser("show", help="draw a world top-down to a PNG")
    show.add_argument("file", help="a world YAML file or a shipped name (scenario2)")
    show.add_argument("--png", required=True, metavar="OUT.png", help="where to write the picture")
    cli_args.add_pose_option(show, text="target pose index (0-based; default 0)")
    show.add_argument(
        "--seed",
        type=cli_args.seed,
        default=None,
        metavar="S",
        help="draw seed S's randomised layout (default: the nominal layout)",
    )
    cli_args.add_object_option(show, text="replace the target (e.g. mustard_bottle)")
    show.set_defaults(func=_show)
    gen = wsub.add_parser(
        "generate",
        help="write a procedurally generated world file (deterministic per seed)",
        description="Rooms joined by doorways, furniture of realistic sizes and heights (against "
        "walls, in corners, turned), obstacles, distractors and decoys, a target on a "
        "reachable table, a place region on another support and a start that has to "
        "search (docs/simulator.md, 'Generated worlds'). The file passes 'world check'.",
    )
    gen.add_argument("--seed", type=int, required=True, metavar="S", help="the world's seed (same seed, same file)")
    gen.add_argument("--rooms", default="1-4", metavar="N|LO-HI", help="room count or range, 1-4 (default 1-4)")
    gen.add_argument(
        "--clutter",
        choices=("low", "high"),
        default=None,
        help="distractors on the target's table and elsewhere (default: the seed picks)",
    )
    gen.add_argument(
        "--objects",
        default=None,
        metavar="KIND,...",
        help="catalogue kinds the target is drawn from (default: every kind the hand can hold)",
    )
    gen.add_argument("--out", required=True, metavar="FILE.yaml", help="where to write the world file")
    gen.set_defaults(func=_generate)
    lst = wsub.add_parser("list", help="list the shipped worlds (sim_worlds/)")
    lst.set_defaults(func=_list)

    rsub = cli_args.add_command_group(subparsers, "robot", metavar="ACTION", help="the simulated robot's model")
    urdf = rsub.add_parser("urdf", help="print the path of the URDF the simulator loads")
    urdf.set_defaults(func=_urdf)


def _check(args: argparse.Namespace) -> int:
    try:
        spec = load_world(args.file)
    except ValidationError as err:
        for line in err.errors:
            print(line)
        print(f"{len(err.errors)} error(s)")
        return 2
    print(
        f"{spec.path}: ok ({len(spec.walls)} walls, {len(spec.tables)} tables, {len(spec.objects)} objects, "
        f"{len(spec.target.poses)} target poses)"
    )
    return 0


def _show(args: argparse.Namespace) -> int:
    if not args.png.lower().endswith(".png"):
        raise UserError(f"--png {args.png}: the picture is a PNG; name it .png")
    cli_args.check_out_file(args.png, "--png")
    spec = load_world(args.file)
    resolved = resolve_world(spec, pose=args.pose, seed=args.seed, object_label=args.object)
    try:
        out = draw_world(resolved, args.png)
    except OSError as err:
        raise UserError(f"cannot write {args.png!r}: {err.strerror}; fix the path") from None
    print(out)
    return 0


def _generate(args: argparse.Namespace) -> int:
    objects = tuple(k.strip() for k in args.objects.split(",") if k.strip()) if args.objects else ()
    options = GenOptions(seed=args.seed, rooms=parse_rooms(args.rooms), clutter=args.clutter, objects=objects)
    world = generate(options)
    out = Path(args.out)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(world.text)
    except OSError as err:
        raise UserError(f"cannot write {args.out!r}: {err.strerror}; fix the path") from None
    try:
        spec = load_world(out)
    except ValidationError as err:  # a generator bug: say so, keep the file for the report
        for line in err.errors:
            print(line)
        print(f"{len(err.errors)} error(s) in the generated world; please report seed {args.seed}")
        return 2
    f = world.features
    print(
        f"{out}: {len(spec.rooms)} room(s), {len(spec.tables)} tables, {len(spec.objects) + 1} objects; target "
        f"{f['object']} on {spec.target.on} (h {f['target_height']:g} m, {f['target_placement']}), place on "
        f"{spec.place_target.on if spec.place_target else '-'}, clutter {f['clutter']}"
    )
    return 0


def _list(args: argparse.Namespace) -> int:
    for name in shipped_worlds():
        try:
            spec = load_world(name)
            print(f"{name:12s} {spec.description}")
        except ValidationError as err:
            print(f"{name:12s} (invalid: {err})")
    print(f"(from {WORLDS_DIR})")
    return 0


def _urdf(args: argparse.Namespace) -> int:
    print(urdf_path())
    return 0
