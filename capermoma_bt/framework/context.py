"""What a skill gets from the framework: everything it may touch, handed to ``Skill.setup()``.

There are no globals: the robot, the world, the clock and the random generator travel in a
:class:`SkillContext`, so two trees (or two trials) can run in one process without sharing state.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from capermoma_bt.framework.clock import Clock


def _discard(message: str) -> None:
    """The default log: skills may always call ``context.log``; nobody listens."""


@dataclass(kw_only=True)
class SkillContext:
    """The world as a skill sees it.

    Attributes:
        robot: the robot to command and sense, typically a
            :class:`~capermoma_bt.robot.interface.Robot` (``None`` for trees that need no robot). The
            framework never looks inside it, so it is typed ``Any`` and the framework imports no robot code.
        clock: sim time (``now()``); usually the simulator or the robot itself.
        rng: the seeded random generator every skill draws from (never the global one).
        world: the simulated world, for oracle skills and metrics only (``None`` on a real robot).
        params: run-wide settings (from the command line or a trial configuration).
        services: shared algorithm objects (maps, detectors, planners) by name, created once per run.
        log: where a skill's human-readable messages go (the terminal view and the tick log).
    """

    robot: Any
    clock: Clock
    rng: np.random.Generator
    world: Any = None
    params: dict[str, Any] = field(default_factory=dict)
    services: dict[str, Any] = field(default_factory=dict)
    log: Callable[[str], None] = _discard
