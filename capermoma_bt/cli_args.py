"""Argument checks that every ``capermoma`` command shares: numbers, seeds, output paths.

The number types are ``argparse`` types (a bad value is argparse's one-line error, exit 2); the
path checks raise :class:`~capermoma_bt.errors.UserError` and are called before a command does
anything, so that a run with a bad ``--out`` fails before it starts instead of after the work,
and nothing is written (or overwritten) before every argument is known to be good. A command's
help comes from its function's docstring (:func:`doc_help`), a settings dataclass from the options
named like its fields (:func:`settings_from_args`).
"""

from __future__ import annotations

import argparse
import dataclasses
import inspect
import math
import os
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from capermoma_bt.errors import UserError

#: Seeds are 32-bit: every generator a trial uses accepts them, and a campaign derives them so.
MAX_SEED = 2**32 - 1


def seed(text: str) -> int:
    """An ``argparse`` type: a seed, an integer in [0, 2**32 - 1]."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"a seed is a whole number in 0..{MAX_SEED}, not {text!r}") from None
    if not 0 <= value <= MAX_SEED:
        raise argparse.ArgumentTypeError(f"a seed is a whole number in 0..{MAX_SEED}, not {text}")
    return value


def number(
    *, minimum: float | None = None, above: float | None = None, maximum: float | None = None, integer: bool = False
) -> Callable[[str], float]:
    """An ``argparse`` type: a finite number (NaN and inf are refused) within the given bounds.

    Args:
        minimum: the smallest value allowed.
        above: values must be greater than this.
        maximum: the largest value allowed.
        integer: whole numbers only (returns an ``int``).
    """
    kind = "a whole number" if integer else "a number"
    bounds = []
    if minimum is not None:
        bounds.append(f">= {minimum:g}")
    if above is not None:
        bounds.append(f"> {above:g}")
    if maximum is not None:
        bounds.append(f"<= {maximum:g}")
    wanted = kind + (" " + " and ".join(bounds) if bounds else "")

    def parse(text: str):
        try:
            value = int(text) if integer else float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be {wanted}, not {text!r}") from None
        if (
            not math.isfinite(value)
            or (minimum is not None and value < minimum)
            or (above is not None and value <= above)
            or (maximum is not None and value > maximum)
        ):
            raise argparse.ArgumentTypeError(f"must be {wanted}, not {text}")
        return value

    parse.__name__ = "integer" if integer else "number"  # argparse names the type in some messages
    return parse


def _nearest_existing(path: Path) -> Path:
    probe = path
    while not probe.exists() and probe != probe.parent:
        probe = probe.parent
    return probe


def _writable_folder(folder: Path) -> bool:
    """Whether a file can be created in ``folder`` (tried: permissions alone lie to root and on read-only mounts)."""
    try:
        with tempfile.TemporaryFile(dir=folder):
            return True
    except OSError:
        return False


def _check_folder(out: Path, flag: str, shown: Path) -> None:
    """``out`` exists as a folder or can be created, and files can be made there; messages name ``shown``."""
    if out.exists() and not out.is_dir():
        raise UserError(f"{flag} {shown}: '{out}' is a file, not a folder; choose another path")
    base = _nearest_existing(out.absolute())
    if not base.is_dir():
        raise UserError(f"{flag} {shown}: '{base}' is a file, so no folder can be made there; choose another path")
    if not _writable_folder(base):
        raise UserError(
            f"{flag} {shown}: cannot write in '{base}' (no permission, or a read-only file system); "
            f"choose a folder you can write to"
        )


def check_out_dir(path: str | os.PathLike[str], flag: str) -> Path:
    """``path`` as a folder the command may create and write into; :class:`UserError` if it cannot be.

    Nothing is created: the folder (or the nearest existing folder above it) is only checked.
    """
    out = Path(path)
    if str(path).strip() == "":
        raise UserError(f"{flag}: an empty path; name a folder")
    if out.exists() and not out.is_dir():
        raise UserError(f"{flag} {out}: is a file, not a folder; name a folder (it is created if missing)")
    _check_folder(out, flag, out)
    return out


def check_out_file(path: str | os.PathLike[str], flag: str, *, suffixes: Sequence[str] = ()) -> Path:
    """``path`` as a file the command may write (its folder is created when missing); :class:`UserError` if not.

    Args:
        path: the file.
        flag: how messages name the argument (``--out``, ``B``).
        suffixes: the extensions allowed (lower case, with the dot); empty for any.
    """
    out = Path(path)
    if str(path).strip() == "" or out.name in ("", ".", ".."):
        raise UserError(f"{flag} {str(path)!r}: name a file")
    if suffixes and out.suffix.lower() not in suffixes:
        raise UserError(f"{flag} {out}: the file must end in {' or '.join(suffixes)}")
    if out.is_dir():
        raise UserError(f"{flag} {out}: is a folder; name the file to write")
    _check_folder(out.absolute().parent, flag, out)
    if out.exists() and not os.access(out, os.W_OK):
        raise UserError(f"{flag} {out}: the file exists and cannot be written; choose another path")
    return out


def add_pose_option(parser: argparse.ArgumentParser, *, text: str) -> None:
    """Add ``--pose K`` (default 0): a world's target pose, counted from 0 (the thesis counts from 1).

    Args:
        parser: the command's parser.
        text: the option's help.
    """
    parser.add_argument("--pose", type=number(minimum=0, integer=True), default=0, metavar="K", help=text)


def add_no_progress_option(parser: argparse.ArgumentParser) -> None:
    """Add ``--no-progress``: no progress bar (for logs and scripts).

    Args:
        parser: the command's parser.
    """
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def add_object_option(parser: argparse.ArgumentParser, *, text: str) -> None:
    """Add ``--object NAME`` (default None: the world's own target): a catalogue kind to use as the target.

    Args:
        parser: the command's parser.
        text: the option's help.
    """
    parser.add_argument("--object", metavar="NAME", default=None, help=text)


def add_command_group(
    subparsers: argparse._SubParsersAction, name: str, *, metavar: str, **options: Any
) -> argparse._SubParsersAction:
    """Add the command ``name`` that has subcommands of its own (``capermoma world check``).

    Without a subcommand it prints its help and exits 2. The subcommand given is the parsed
    arguments' ``<name>_command``.

    Args:
        subparsers: the command's subcommands (``add_subparsers``).
        name: the group's name.
        metavar: how the help names the subcommand (``ACTION``).
        options: further keywords of ``add_parser`` (``help``, ``description``).

    Returns:
        The group's subcommands, to add them to.
    """
    parser = subparsers.add_parser(name, **options)
    parser.set_defaults(func=lambda args: _print_help(parser))
    return parser.add_subparsers(dest=f"{name}_command", metavar=metavar)


def _print_help(parser: argparse.ArgumentParser) -> int:
    parser.print_help()
    return 2


def settings_from_args(settings: Any, args: argparse.Namespace, **overrides: Any) -> Any:
    """A settings dataclass whose fields take the options of the same name, the others their defaults.

    Args:
        settings: the dataclass (``TrainSettings``).
        args: the parsed arguments; an option sets the field its ``dest`` names (``--stop-after``:
            ``stop_after``).
        overrides: the fields an option does not name as they are (``dice_predicted=not args.x``).
    """
    given = {f.name: getattr(args, f.name) for f in dataclasses.fields(settings) if hasattr(args, f.name)}
    return settings(**{**given, **overrides})


def doc_help(command: Callable[..., Any]) -> dict[str, Any]:
    """A command's ``help`` and ``description`` from its function's docstring, for ``add_parser``.

    The docstring's first paragraph is the line the command list shows (``help``), the paragraphs
    after it are what ``capermoma COMMAND --help`` shows (``description``), up to a Google section
    (``Args:``, ``Returns:``); argparse fills the text, so the docstring's line breaks do not matter.
    """
    paragraphs = inspect.cleandoc(command.__doc__ or "").split("\n\n")
    help_text, rest = " ".join(paragraphs[0].split()), []
    for paragraph in paragraphs[1:]:
        if paragraph.split(":")[0] in ("Args", "Returns", "Raises", "Example", "Examples"):
            break
        rest.append(" ".join(paragraph.split()))
    return {"help": help_text, "description": " ".join(rest)} if rest else {"help": help_text}
