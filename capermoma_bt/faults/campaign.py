"""``capermoma bench faults``: Experiment 1's scenarios, once without faults and once under each fault.

Every scenario runs the same trials (same seeds, so the same layout and sensor noise) fault-free
and under each fault on its own, so that a difference in the outcome is the fault's doing. One pose
per scenario keeps the campaign affordable on a small machine (``--trials`` repeats it with more seeds).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from capermoma_bt.faults.registry import FAULTS
from capermoma_bt.faults.spec import FaultSpec, canonical, parse_faults

#: The target poses each scenario runs (indices; the thesis' pose 1).
FAULT_POSES: tuple[int, ...] = (0,)
#: The trial-id word of the fault-free reference.
REFERENCE = "none"


def campaign_faults(spec: str | None) -> tuple[FaultSpec, ...]:
    """The faults the campaign runs one by one: those of ``spec``, or every registered fault with its
    defaults when ``spec`` names none."""
    chosen = parse_faults(spec, where="--faults")
    return chosen or parse_faults(",".join(FAULTS))


def fault_specs(
    make_spec: Callable[[str, int, int, str, dict[str, Any]], Any],
    *,
    scenarios: Sequence[str],
    trials: int,
    options: dict[str, Any],
    poses: Sequence[int] = FAULT_POSES,
) -> list[Any]:
    """The campaign's specs: per scenario, pose and repetition, the reference and one trial per fault.

    Args:
        make_spec: ``(world, pose, rep, fault word, options) -> TrialSpec``; the campaign module's
            (it owns seeds and trial ids); the fault word goes into the trial id.
        scenarios: the worlds.
        trials: repetitions.
        options: the campaign's options; ``options["faults"]`` (``--faults``) picks the faults.
    """
    faults = campaign_faults(options.get("faults"))
    base = {k: v for k, v in options.items() if k != "faults"}
    out = []
    for world in scenarios:
        for pose in poses:
            for rep in range(trials):
                out.append(make_spec(world, pose, rep, REFERENCE, dict(base)))
                for fault in faults:
                    out.append(make_spec(world, pose, rep, fault.name, {**base, "faults": canonical([fault])}))
    return out
