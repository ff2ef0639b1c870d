"""Contexts for the runner: a skill context over a robot, and the simulation the runner steps.

The framework's :class:`~capermoma_bt.framework.context.SkillContext` knows no robot; this module
joins it with one: the kinematic stand-in (:func:`standin_context`) or a PyBullet session
(:func:`world_context`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from capermoma_bt.errors import UserError
from capermoma_bt.framework.context import SkillContext
from capermoma_bt.lazy_modules import lazy_module
from capermoma_bt.robot.standin import StandinRobot

# PyBullet stands behind it: imported only when a command runs in a world
sim_session = lazy_module("capermoma_bt.sim.session", cache=False)


def standin_context(seed: int = 0, **robot_kwargs: Any) -> tuple[SkillContext, StandinRobot]:
    """A skill context on a fresh stand-in robot, and the robot (which is also the Simulation to step).

    Args:
        seed: the seed of the context's random generator (and its ``params["seed"]``).
        **robot_kwargs: passed to :class:`~capermoma_bt.robot.standin.StandinRobot`.
    """
    robot = StandinRobot(**robot_kwargs)
    context = SkillContext(robot=robot, clock=robot, rng=np.random.default_rng(seed), params={"seed": seed})
    return context, robot


def world_context(world: str, *, seed: int, gui: bool = False) -> tuple[SkillContext, Any]:
    """A skill context on the simulated HSR in ``world`` and the PyBullet session the runner steps.

    Raises:
        UserError: the simulator cannot be imported (one line, with what to do).
    """
    try:
        session_module = sim_session.load()
    except ModuleNotFoundError as err:
        if err.name in ("capermoma_bt.sim.session", "capermoma_bt.sim"):
            raise UserError(
                f"--world {world}: the simulator (capermoma_bt.sim.session) is not installed in "
                f"this version; run without --world to use the stand-in robot"
            ) from None
        raise UserError(f"--world {world}: the simulator could not be imported: {err}") from None
    opened = session_module.open_session(world, seed=seed, gui=gui)
    if isinstance(opened, tuple):
        return opened
    context = SkillContext(
        robot=opened.robot,
        clock=opened,
        world=getattr(opened, "world", None),
        rng=np.random.default_rng(seed),
        params={"seed": seed, "world": world},
    )
    return context, opened
