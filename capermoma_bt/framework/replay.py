"""Replaying a tick log through the same view a run uses."""

from __future__ import annotations

import time
from collections.abc import Iterable
from pathlib import Path

from rich.console import Console

from capermoma_bt.framework.ticklog import TickLog, read_tick_log
from capermoma_bt.framework.viz import make_view


def replay(
    log: TickLog | str | Path,
    *,
    viz: str = "changes",
    speed: float = 0.0,
    watch: Iterable[str] = (),
    console: Console | None = None,
) -> TickLog:
    """Show a recorded run again.

    Args:
        log: a tick log, or its path.
        viz: ``live``, ``changes`` or ``none``.
        speed: sim time runs ``speed`` times faster than wall time (0: as fast as it goes).
        watch: blackboard keys to show (default: those the run watched).
        console: the rich console (default: stdout).
    """
    if not isinstance(log, TickLog):
        log = read_tick_log(log)
    view = make_view(viz, console=console, watch=watch)
    view.start(log.header)
    t_wall0 = time.perf_counter()
    t_sim0 = log.ticks[0]["sim_time"] if log.ticks else 0.0
    try:
        for record in log.ticks:
            if speed > 0:
                ahead = (record["sim_time"] - t_sim0) / speed - (time.perf_counter() - t_wall0)
                if ahead > 0:
                    time.sleep(ahead)
            view.tick(record)
    finally:
        end = log.end or {
            "type": "end",
            "outcome": "INCOMPLETE (the log ends early)",
            "ticks": len(log.ticks),
            "sim_time": log.ticks[-1]["sim_time"] if log.ticks else 0.0,
            "wall_time": log.ticks[-1]["wall_time"] if log.ticks else 0.0,
        }
        view.end(end)
    return log
