"""The named faults: what each one is, where it acts, its parameters and their defaults.

A fault type is a :class:`FaultType`: a name, a one-line description, the boundary it acts at
(where a real fault of its kind would arise), what the robot can sense of it, and its parameters
(:class:`Param`, each with a default, a range and a help line). :data:`FAULTS` holds every fault
type, in the order ``capermoma bench faults`` runs them, read once from the table
``faults.yaml`` beside this module; :mod:`capermoma_bt.faults.spec` parses
the ``--faults`` syntax against it and :mod:`capermoma_bt.faults.inject` builds the faults.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml


@dataclass(frozen=True)
class Param:
    """One parameter of a fault.

    Attributes:
        name: the key in the ``--faults`` syntax (``p`` in ``detector_miss:p=0.3``).
        default: its value when the spec leaves it out; its type (float, int or str) is the parameter's.
        help: one line: what it means, with its unit.
        low, high: the closed range a number must lie in (``None``: unbounded on that side).
    """

    name: str
    default: float | int | str
    help: str
    low: float | None = None
    high: float | None = None

    @property
    def kind(self) -> type:
        return type(self.default)

    def convert(self, text: str) -> float | int | str:
        """The value of ``text`` for this parameter.

        Raises:
            ValueError: not a value of the parameter's type, or out of its range (the message says which).
        """
        if self.kind is str:
            if not text or not all(c.isalnum() or c in "_-." for c in text):
                raise ValueError(f"must be a name (letters, digits, '_', '-', '.'), not {text!r}")
            return text
        try:
            value: float | int = int(text) if self.kind is int else float(text)
        except ValueError:
            raise ValueError(f"must be {'an integer' if self.kind is int else 'a number'}, not {text!r}") from None
        if value != value or value in (float("inf"), float("-inf")):
            raise ValueError(f"must be a finite number, not {text!r}")
        if (self.low is not None and value < self.low) or (self.high is not None and value > self.high):
            raise ValueError(f"must be in [{_bound(self.low)}, {_bound(self.high)}], not {text}")
        return value

    def range_text(self) -> str:
        if self.kind is str:
            return "a name"
        if self.low is None and self.high is None:
            return "any"
        return f"[{_bound(self.low)}, {_bound(self.high)}]"


def _bound(value: float | None) -> str:
    return "inf" if value is None else f"{value:g}"


@dataclass(frozen=True)
class FaultType:
    """A kind of fault the trial can inject.

    Attributes:
        name: its name in ``--faults`` (``detector_miss``).
        description: one line: what goes wrong.
        boundary: where it acts (the interface it wraps or the simulator part it changes).
        sensed: what the robot can sense of it (it is never told that a fault is active).
        params: its parameters, with defaults.
    """

    name: str
    description: str
    boundary: str
    sensed: str
    params: tuple[Param, ...] = ()

    def param(self, name: str) -> Param | None:
        return next((p for p in self.params if p.name == name), None)

    def defaults(self) -> dict[str, Any]:
        return {p.name: p.default for p in self.params}


def _read_faults(path: Path) -> dict[str, FaultType]:
    """The fault types of the table file ``path`` (``faults.yaml`` beside this module), by name, in its order."""
    entries = yaml.safe_load(path.read_text(encoding="utf-8"))
    faults = (
        FaultType(**{**entry, "params": tuple(Param(**param) for param in entry.get("params", ()))})
        for entry in entries
    )
    return {fault.name: fault for fault in faults}


#: Every fault type by name, in the order ``capermoma bench faults`` runs them (the table is ``faults.yaml``).
FAULTS: Mapping[str, FaultType] = _read_faults(Path(__file__).with_name("faults.yaml"))
