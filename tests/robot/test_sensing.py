"""The ``--sensing`` spec: presets, step names, ``no-`` words, clear errors, and where it is recorded."""

from __future__ import annotations

import pytest

from capermoma_bt.cli import build_parser
from capermoma_bt.errors import UserError
from capermoma_bt.experiments.settings import TrialSettings
from capermoma_bt.robot.sensing import DEFAULT_SENSING, PRESETS, STEPS, Sensing, parse_sensing


def test_the_fields_are_the_steps():
    assert Sensing().on() == ()
    assert tuple(Sensing.__dataclass_fields__) == tuple(STEPS)
    assert PRESETS["honest"] == tuple(STEPS) and PRESETS["ideal"] == ()


@pytest.mark.parametrize(
    ("spec", "on"),
    [
        (None, PRESETS[DEFAULT_SENSING]),
        ("", PRESETS[DEFAULT_SENSING]),
        ("ideal", ()),
        ("honest", tuple(STEPS)),
        ("odometry", ("odometry",)),
        ("ideal, arm_accel ,odometry", ("odometry", "arm_accel")),  # STEPS order, spaces ignored
        ("honest,no-arm_accel", ("odometry", "grasp_sensing", "perceived_scene")),
        ("odometry,ideal", ()),  # read left to right: a preset resets
    ],
)
def test_specs(spec, on):
    assert parse_sensing(spec).on() == on


def test_canonical_round_trips():
    for spec in ("ideal", "honest", "odometry", "grasp_sensing,arm_accel", "honest,no-odometry"):
        sensing = parse_sensing(spec)
        assert parse_sensing(sensing.canonical()) == sensing
    assert parse_sensing("odometry,grasp_sensing,arm_accel,perceived_scene").canonical() == "honest"
    assert parse_sensing("no-odometry").canonical() == "ideal"


@pytest.mark.parametrize(("spec", "hint"), [("odometri", "odometry"), ("Honest", "honest"), ("no-gaze", None)])
def test_unknown_words_are_one_clear_line(spec, hint):
    with pytest.raises(UserError) as err:
        parse_sensing(spec, where="--sensing")
    text = str(err.value)
    assert "\n" not in text and "--sensing" in text and "known:" in text
    assert (f"did you mean {hint!r}" in text) if hint else ("did you mean" not in text)


def test_the_trial_settings_carry_it():
    assert TrialSettings.from_options({}).sensing == DEFAULT_SENSING
    settings = TrialSettings.from_options({"sensing": "honest,no-arm_accel"})
    assert settings.sensing == "odometry,grasp_sensing,perceived_scene"
    assert TrialSettings.from_options(settings.to_options()) == settings
    with pytest.raises(UserError, match="option sensing"):
        TrialSettings.from_options({"sensing": "perfect"})


def test_the_command_line_takes_it():
    args = build_parser().parse_args(["bench", "exp1", "--sensing", "honest"])
    assert args.sensing == "honest"
    args = build_parser().parse_args(["run", "trees/capermoma.xml", "--world", "scenario1", "--sensing", "odometry"])
    assert args.sensing == "odometry"
