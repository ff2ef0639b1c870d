"""The names of the former ``capermoma_bt.sim.world``, for code not yet moved to the modules by concept.

The world is now read, laid out, built and observed by one module each:
:mod:`~capermoma_bt.sim.catalog` (object kinds), :mod:`~capermoma_bt.sim.world_spec` (the parsed
file), :mod:`~capermoma_bt.sim.world_file` (reading it), :mod:`~capermoma_bt.sim.layout`
(placements, checks, randomisation), :mod:`~capermoma_bt.sim.world_build` (PyBullet bodies) and
:mod:`~capermoma_bt.sim.ground_truth` (metrics). Import from those. This module only keeps
``capermoma_bt.sim.perception_data`` (owned elsewhere) working until it imports them too; then it
goes.
"""

from __future__ import annotations

from capermoma_bt.sim.catalog import CATALOG, ObjectKind, PartSpec
from capermoma_bt.sim.catalog import part_half_height as _half_height
from capermoma_bt.sim.catalog import part_volume as _volume
from capermoma_bt.sim.world_build import FLOOR_RGBA, WALL_RGBA, object_body
from capermoma_bt.sim.world_build import static_box as _static_box
from capermoma_bt.sim.world_build import table_body as _table_body
from capermoma_bt.sim.world_spec import TABLE_RGBA, TableSpec

__all__ = ["CATALOG", "FLOOR_RGBA", "TABLE_RGBA", "WALL_RGBA", "ObjectKind", "PartSpec", "TableSpec", "object_body",
           "_half_height", "_static_box", "_table_body", "_volume"]
