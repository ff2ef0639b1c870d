"""Which realism steps of the robot's sensing and actuation a trial turns on (``--sensing``).

Each step replaces something the simulator could tell the robot for free with what the real HSR has
to do (docs/robot.md, "Sensing"). They can be turned off one by one, by name, for ablations; the
result files record the set a trial ran with. Light on purpose: the command line, the trial's
settings and the simulated robot all read it.

Spec syntax: a comma-separated list of step names and presets, read left to right; a name turns
its step on, ``no-NAME`` turns it off; ``ideal`` turns all off and ``honest`` turns all on. Examples:
``honest``, ``ideal,odometry``, ``honest,no-arm_accel``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from capermoma_bt.errors import UserError, close_match

#: Each realism step and what turning it on means.
STEPS: dict[str, str] = {
    "odometry": "the base pose comes from drifting wheel odometry corrected by laser scan matching, not the true pose",
    "grasp_sensing": "held, slipped and missed come from the finger joints, motor effort and wrist force sensor, "
    "not from contact ids",
    "arm_accel": "arm joint legs obey acceleration limits (no start or stop at full velocity)",
    "perceived_scene": "arm plans and base placement are checked against the robot's own voxel and laser maps "
    "and its reconstruction of the held object, not a copy of the true world",
}

#: Named sets of steps.
PRESETS: dict[str, tuple[str, ...]] = {"ideal": (), "honest": tuple(STEPS)}

#: The sensing a trial uses when none is named (``run --sensing``, ``bench --sensing``, a simulation
#: session): everything the real robot has to do; ``ideal`` is the named ablation.
DEFAULT_SENSING = "honest"

#: What a stored result that records no sensing ran with: it was written while ``ideal`` was the
#: default and only other sets were written into the spec.
UNRECORDED_SENSING = "ideal"


@dataclass(frozen=True)
class Sensing:
    """The realism steps that are on (``True``) for one trial; the field names are :data:`STEPS`' keys."""

    odometry: bool = False
    grasp_sensing: bool = False
    arm_accel: bool = False
    perceived_scene: bool = False

    def on(self) -> tuple[str, ...]:
        """The names of the steps that are on, in :data:`STEPS` order."""
        return tuple(name for name in STEPS if getattr(self, name))

    def canonical(self) -> str:
        """The shortest spec that gives these steps: a preset's name where one matches, else the names."""
        on = self.on()
        for preset, steps in PRESETS.items():
            if on == steps:
                return preset
        return ",".join(on)


def parse_sensing(spec: str | None, *, where: str = "--sensing") -> Sensing:
    """The :class:`Sensing` a spec names (``None`` or ``""``: the default).

    Raises:
        UserError: an unknown word, with the known ones and a "did you mean".
    """
    if spec is None or not str(spec).strip():
        spec = DEFAULT_SENSING
    if not isinstance(spec, str):
        raise UserError(f"sensing must be a string such as 'honest' or 'ideal,odometry', not {spec!r}", where=where)
    result = Sensing()
    known = [*PRESETS, *STEPS, *(f"no-{name}" for name in STEPS)]
    for raw in spec.split(","):
        word = raw.strip()
        if word in PRESETS:
            result = Sensing(**{name: name in PRESETS[word] for name in STEPS})
        elif word in STEPS:
            result = replace(result, **{word: True})
        elif word.startswith("no-") and word[3:] in STEPS:
            result = replace(result, **{word[3:]: False})
        else:
            hint = close_match(word, known)
            raise UserError(
                f"unknown sensing step {word!r}{f' (did you mean {hint!r}?)' if hint else ''}; "
                f"known: {', '.join(known)}",
                where=where,
            )
    return result
