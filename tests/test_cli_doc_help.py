"""A command's help and description from its function's docstring (``cli_args.doc_help``)."""

from __future__ import annotations

import argparse

from capermoma_bt import cli_args
from capermoma_bt.app import cli_perception


def _command(args: argparse.Namespace) -> int:
    """count the frames of a data set

    Read every shard under DIR and print how
    many frames it holds.

    A second paragraph.

    Args:
        args: the parsed arguments (not part of the help).
    """
    return 0


def _bare(args: argparse.Namespace) -> int:
    """list the shards"""
    return 0


def test_first_paragraph_is_help_the_rest_up_to_a_section_is_the_description() -> None:
    assert cli_args.doc_help(_command) == {
        "help": "count the frames of a data set",
        "description": "Read every shard under DIR and print how many frames it holds. A second paragraph.",
    }
    assert cli_args.doc_help(_bare) == {"help": "list the shards"}


def test_a_command_shows_its_docstring_in_the_help() -> None:
    parser = argparse.ArgumentParser(prog="capermoma")
    cli_perception.register(parser.add_subparsers())
    sub = parser._subparsers._group_actions[0].choices["perception"]
    assert sub.description.startswith("Render labelled RGB-D frames of procedural scenes in the simulator, train")
    evaluate = sub._subparsers._group_actions[0].choices["eval"]
    assert "latency is timed on one CPU core" in evaluate.format_help()
