"""What every fault has: its spec, its own seeded random stream, and a record of what it did."""

from __future__ import annotations

import zlib
from collections.abc import Callable
from typing import Any

import numpy as np

from capermoma_bt.faults.spec import FaultSpec

#: Mixed into each fault's seed, so that its stream is independent of every other stream of the trial.
FAULT_SEED_SALT = 0xFA175


def fault_rng(seed: int, name: str) -> np.random.Generator:
    """The random stream of fault ``name`` in the trial of ``seed``: one per fault, so that adding a
    fault to a spec leaves the draws of the others unchanged."""
    return np.random.default_rng(
        np.random.SeedSequence([int(seed) & 0xFFFFFFFF, FAULT_SEED_SALT, zlib.crc32(name.encode())])
    )


class Fault:
    """One injected fault. Subclasses implement the hooks of their boundary.

    Args:
        spec: the fault's name and parameters.
        rng: its random stream (:func:`fault_rng`).
        record: where it reports what it did: ``record(text)`` (the injector stamps it with sim time).
    """

    def __init__(self, spec: FaultSpec, rng: np.random.Generator, record: Callable[[str], None]) -> None:
        self.spec = spec
        self.p: dict[str, Any] = dict(spec.params)
        self.rng = rng
        self.record = record
        #: how often the fault acted (a dropped detection, a dropped frame, a slipped command...)
        self.count = 0

    @property
    def name(self) -> str:
        return self.spec.name
