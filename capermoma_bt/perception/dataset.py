"""The files of a rendered perception data set (``capermoma perception dataset``): its manifest.

The renderer (:mod:`capermoma_bt.sim.perception_data`) writes them; training and evaluation
(:mod:`capermoma_bt.perception.learning`) read them, without the simulator.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from capermoma_bt.errors import UserError


def load_manifest(directory: str | Path) -> dict[str, Any]:
    """The manifest of a generated data set; :class:`UserError` when there is none."""
    path = Path(directory) / "manifest.json"
    if not path.is_file():
        raise UserError(
            f"{directory}: no manifest.json; make the data set with 'capermoma perception dataset "
            f"--out {directory} --images N --seed S'"
        )
    return json.loads(path.read_text())
