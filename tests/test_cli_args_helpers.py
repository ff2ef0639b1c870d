"""cli_args helpers: a command's help from its docstring, settings from the options of the same name."""

from __future__ import annotations

import argparse

from capermoma_bt import cli_args
from capermoma_bt.app import cli_perception
from capermoma_bt.perception import learning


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


def test_train_options_set_the_fields_they_name_and_leave_the_rest_at_their_defaults() -> None:
    parser = argparse.ArgumentParser(prog="capermoma")
    cli_perception.register(parser.add_subparsers())
    argv = ["perception", "train", "--data", "d", "--epochs", "3", "--stop-after", "2", "--dice", "0.5"]
    args = parser.parse_args([*argv, "--dice-present-only", "--output-stride", "1", "--seed", "7"])
    settings = cli_args.settings_from_args(
        learning.TrainSettings, args, dice_weight=args.dice, dice_predicted=not args.dice_present_only
    )
    assert settings == learning.TrainSettings(
        epochs=3, stop_after=2, dice_weight=0.5, dice_predicted=False, output_stride=1, seed=7
    )
