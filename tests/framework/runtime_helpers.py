"""Test skills and helpers shared by the runtime tests (not a test module)."""

from __future__ import annotations

import numpy as np

from capermoma_bt.errors import WallClockGuard
from capermoma_bt.framework.catalog import NodeCatalog
from capermoma_bt.framework.skill import InOutPort, InputPort, OutputPort, Skill, Status
from capermoma_bt.testing import catalog_with, write_tree
from capermoma_bt.testing import load_tree_text as load_xml_text

__all__ = ["TEST_SKILLS", "load_xml_text", "make_catalog", "write_tree"]


class Emit(Skill):
    """Write a value to an output port and succeed."""

    ports = (
        InputPort("value", float, default=1.5, description="what to write"),
        OutputPort("out", float, description="the value"),
    )

    def step(self) -> Status:
        self.write("out", self.read("value"))
        return Status.SUCCESS


class Expect(Skill):
    """Succeed when the input equals `equals` (both as given), else fail with the reason."""

    ports = (
        InputPort("value", float, description="what arrives"),
        InputPort("equals", float, description="what it must be"),
    )

    def step(self) -> Status:
        got = self.read("value")
        return Status.SUCCESS if got == self.read("equals") else self.fail(f"got {got}")


class Boom(Skill):
    """Raise in the phase named by `where` (``guard``: a wall-clock guard fires in step)."""

    ports = (InputPort("where", str, default="step", description="start, step, stop or guard"),)

    def start(self) -> None:
        if self.read("where") == "start":
            raise RuntimeError("boom in start")

    def step(self) -> Status:
        if self.read("where") == "step":
            raise RuntimeError("boom in step")
        if self.read("where") == "guard":
            raise WallClockGuard("planning ran past 10 x its budget")
        return Status.SUCCESS

    def stop(self, new_status: Status) -> None:
        if self.read("where") == "stop":
            raise RuntimeError("boom in stop")


class Forever(Skill):
    """RUNNING forever; counts its stops."""

    budget_s = 0.0
    ports = (OutputPort("stops", int, description="how often stop() ran"),)

    def setup(self, context) -> None:
        self.stopped: list[str] = []

    def step(self) -> Status:
        return Status.RUNNING

    def stop(self, new_status: Status) -> None:
        self.stopped.append(new_status.name)


class Slow(Forever):
    """RUNNING forever, with a default budget of 0.5 s of sim time."""

    budget_s = 0.5


class Cloud(Skill):
    """Write a point array (to check summaries) and a counter."""

    ports = (
        OutputPort("points", object, description="an (N, 3) array"),
        InOutPort("counter", int, description="incremented"),
    )

    def step(self) -> Status:
        self.write("points", np.zeros((5, 3), dtype=np.float32))
        self.write("counter", self.read("counter", 0) + 1)
        return Status.SUCCESS


class Draw(Skill):
    """Draw a number from the context's generator."""

    ports = (OutputPort("sample", float, description="a uniform sample"),)

    def step(self) -> Status:
        self.write("sample", float(self.rng.uniform()))
        return Status.SUCCESS


TEST_SKILLS: dict[str, type[Skill]] = {cls.__name__: cls for cls in (Emit, Expect, Boom, Forever, Slow, Cloud, Draw)}


def make_catalog() -> NodeCatalog:
    return catalog_with(TEST_SKILLS)
