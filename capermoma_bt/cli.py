"""The ``capermoma`` command. Thin: it parses arguments and calls the layers below.

Each command group lives in its own module with ``register(subparsers)``; it adds its parser(s)
and sets ``func`` to a handler ``handler(args) -> int`` (the exit code). A handler signals bad
input by raising :class:`capermoma_bt.errors.UserError`: one line on stderr, exit code 2.

Only the module of the command given is imported (``capermoma tree validate`` never imports the
runner or the experiment campaigns); ``--help``, no command or a word that is no command import them
all, so the help and argparse's "invalid choice" list every command.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

from capermoma_bt import __version__
from capermoma_bt.errors import UserError, ValidationError

#: Modules that contribute commands, in the order they appear in ``--help``, with the commands each
#: adds (``tests/framework/test_lazy_imports.py`` checks the lists against what they register).
COMMAND_MODULES: dict[str, tuple[str, ...]] = {
    "capermoma_bt.app.cli_run": ("run", "demo", "replay"),
    "capermoma_bt.app.cli_tree": ("tree",),
    "capermoma_bt.app.cli_plugins": ("plugins",),
    "capermoma_bt.sim.cli": ("world", "robot"),
    "capermoma_bt.app.cli_reachability": ("reachability",),
    "capermoma_bt.app.cli_bench": ("bench", "report"),
    "capermoma_bt.app.cli_perception": ("perception",),
}


#: Exit code of a bug (an exception that is no UserError): the message says to rerun with --debug.
INTERNAL_ERROR = 70


class ArgumentParser(argparse.ArgumentParser):
    """argparse with its errors on one line (what, where, what to do), exit code 2, for every subcommand."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message}; see '{self.prog} --help'\n")


def command_word(argv: list[str]) -> str | None:
    """The command ``argv`` names (its first word that is neither an option nor ``--plugins``' value).

    ``None`` when there is none, or when ``-h``/``--help`` comes first (the help lists every command).
    """
    words = iter(argv)
    for word in words:
        if word == "--":
            return next(words, None)
        if word == "-h" or (len(word) > 2 and "--help".startswith(word)):
            return None
        if len(word) > 2 and "--plugins".startswith(word):  # argparse takes abbreviations
            next(words, None)
        elif not word.startswith("-"):
            return word
    return None


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The ``capermoma`` parser; with ``command`` (a command name) only the module adding it is imported.

    Args:
        command: the command about to run; ``None`` (or a word that is no command) adds every command.
    """
    modules = [name for name, commands in COMMAND_MODULES.items() if command in commands] or list(COMMAND_MODULES)
    parser = ArgumentParser(
        prog="capermoma",
        description="capermoma_bt: behaviour trees for mobile manipulation with coupled active perception, "
        "driving a simulated Toyota HSR.",
    )
    parser.add_argument("--version", action="version", version=f"capermoma_bt {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks for errors")
    parser.add_argument(
        "--plugins",
        metavar="NAMES",
        help="comma-separated plugin distributions to load (default: all; env CAPERMOMA_PLUGINS)",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module_name in modules:
        try:
            module = importlib.import_module(module_name)
        except ModuleNotFoundError as err:  # a command group not built yet
            if err.name == module_name:
                continue
            raise
        module.register(sub)
    return parser


def _error(line: str) -> None:
    print(f"capermoma: error: {line}", file=sys.stderr)


def _quiet_broken_pipe() -> None:
    """The reader of our output went away (``| head``): stop writing, and let exit not complain."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # no real file descriptor (tests)
        pass


def main(argv: list[str] | None = None) -> int:
    """Run the ``capermoma`` command: 0 done, 1 the task failed, 2 bad input (one line on stderr), 130 ^C.

    A bug (any other exception) is one line too, exit code 70, with the advice to rerun with
    ``--debug``, which shows the traceback.
    """
    for stream in (sys.stdout, sys.stderr):  # file names that are not UTF-8 must not crash a message
        reconfigure = getattr(stream, "reconfigure", None)
        if callable(reconfigure):
            try:
                reconfigure(errors="backslashreplace")
            except (ValueError, OSError):  # pragma: no cover - a detached stream
                pass
    if sys.flags.optimize >= 2:  # node ports are declared in docstrings (framework/port_docs.py)
        print(
            "capermoma: error: python -OO drops the docstrings that declare the node types' ports; "
            "run without -OO (unset PYTHONOPTIMIZE or set it below 2)",
            file=sys.stderr,
        )
        return 2
    words = sys.argv[1:] if argv is None else argv
    parser = build_parser(command_word(words))
    args = parser.parse_args(words)
    if args.plugins is not None:
        if not args.plugins.strip():
            parser.error(
                "argument --plugins: an empty list; name the plugin distributions to load "
                "(see 'capermoma plugins list'), or leave --plugins out to load all"
            )
        os.environ["CAPERMOMA_PLUGINS"] = args.plugins
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        code = int(args.func(args) or 0)
        sys.stdout.flush()  # here, where a closed pipe is caught, not at exit
        return code
    except UserError as err:
        if args.debug:
            raise
        lines = err.errors if isinstance(err, ValidationError) and err.errors else [str(err)]
        for line in lines:
            _error(line)
        return err.exit_code
    except KeyboardInterrupt:
        print("capermoma: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        _quiet_broken_pipe()
        return 1
    except OSError as err:  # the machine said no: a full disk, a path that went away, permissions
        if args.debug:
            raise
        where = f"{err.filename}: " if err.filename else ""
        _error(f"{where}{err.strerror or err}; check the path, its permissions and the free space")
        return 2
    except Exception as err:  # noqa: BLE001 - a bug: one line, not a traceback, unless --debug
        if args.debug:
            raise
        first = str(err).strip().splitlines()
        _error(
            f"internal error {type(err).__name__}{': ' + first[0] if first else ''}; "
            f"rerun with --debug for the traceback and report it"
        )
        return INTERNAL_ERROR


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
