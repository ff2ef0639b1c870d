"""A node catalogue for the tree-file tests: the built-in control nodes plus a few fake skills.

The skills are specs only (no behaviour): tree files are checked against ports, not run.
"""

from __future__ import annotations

from pathlib import Path

from capermoma_bt.framework.catalog import NodeCatalog, NodeSpec, PortSpec
from capermoma_bt.testing import catalog_with

DATA = Path(__file__).parent / "data"


def _ports(*ports: PortSpec) -> dict[str, PortSpec]:
    return {p.name: p for p in ports}


FAKE_SKILLS = (
    NodeSpec(
        "Explore",
        "Action",
        _ports(
            PortSpec("target_label", "input", str, required=True, description="object class to look for"),
            PortSpec("min_score", "input", float, default=0.5, description="lowest detection score accepted"),
            PortSpec("target_pose", "output", "Pose2D", description="where the object was seen"),
        ),
        description="explore until the target is detected",
        distribution="fake-skills",
        version="1.0",
    ),
    NodeSpec(
        "IsDetected",
        "Condition",
        _ports(PortSpec("label", "input", str, required=True, description="object class")),
        distribution="fake-skills",
        version="1.0",
    ),
    NodeSpec(
        "Approach",
        "Action",
        _ports(
            PortSpec("goal", "input", "Pose2D", required=True, description="where to go"),
            PortSpec("tolerance", "input", float, default=0.1, description="metres"),
        ),
        distribution="fake-skills",
        version="1.0",
    ),
    NodeSpec(
        "GraspObject",
        "Action",
        _ports(
            PortSpec("target_pose", "input", "Pose2D", required=True, description="the object"),
            PortSpec("grasp", "output", "Grasp", description="the grasp executed"),
        ),
        distribution="fake-skills",
        version="1.0",
    ),
    NodeSpec(
        "Lift",
        "Action",
        _ports(
            PortSpec("height", "input", float, default=0.05, description="metres"),
            PortSpec("verbose", "input", bool, default=False, description="log more"),
        ),
        distribution="fake-skills",
        version="1.0",
    ),
    NodeSpec("LookAround", "Action", distribution="fake-skills", version="1.0"),
)


def fake_catalog() -> NodeCatalog:
    """CONTROL_NODES plus FAKE_SKILLS."""
    return catalog_with(specs=FAKE_SKILLS)
