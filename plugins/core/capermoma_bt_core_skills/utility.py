"""Waiting, logging and checking the blackboard."""

from __future__ import annotations

from typing import Any

from capermoma_bt.framework.skill import Skill, Status


class Wait(Skill):
    """Wait a number of sim seconds.

    Ports:
        seconds (in float): how long, in seconds of sim time
    """

    def step(self) -> Status:
        return Status.SUCCESS if self.elapsed() >= self.read("seconds") - 1e-9 else Status.RUNNING


class Log(Skill):
    """Write a message to the run's log and the terminal view.

    Ports:
        message (in str): the text
    """

    def step(self) -> Status:
        self.log(self.read("message"))
        return Status.SUCCESS


def _same(value: Any, expected: str) -> bool:
    if isinstance(value, bool):
        return str(value).lower() == expected.strip().lower()
    if isinstance(value, (int, float, str)):
        try:  # numbers compare as numbers, whether they arrive as numbers or as text ("3.0" == "3")
            return float(value) == float(expected)
        except ValueError:
            pass
    return str(value) == expected


class CheckBlackboard(Skill):
    """SUCCESS when a blackboard entry equals a value, FAILURE otherwise (or when it is unset).

    Ports:
        key (in Any): the entry to check, as {key}
        equals (in str): the value it must have (numbers compare as numbers)
    """

    kind = "Condition"

    def step(self) -> Status:
        if not self.is_set("key"):
            return self.fail("the entry holds no value")
        value = self.read("key")
        if _same(value, self.read("equals")):
            return Status.SUCCESS
        return Status.FAILURE  # a condition that does not hold is no error: no failure reason
