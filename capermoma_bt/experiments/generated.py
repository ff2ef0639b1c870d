"""The ``generated`` campaign: the full pipeline on procedurally generated worlds (issue 13).

Trial ``k`` of ``capermoma bench generated --trials N --seed S`` runs on the world that
``capermoma world generate --seed S+k`` writes (:mod:`capermoma_bt.sim.worldgen`, 1-4 rooms, clutter
and target kind drawn from the seed), with the full tree (``trees/capermoma.xml``, placing included,
as Experiment 1). The world files are written to the campaign's ``worlds/`` folder before any
trial starts; the same seed writes the same file, so a resumed campaign finds the same worlds.

Seed ranges (see ``docs/experiments.md``): world seeds below :data:`REPORT_SEED` are for development
(``--seed 0``, the default); the range from :data:`REPORT_SEED` on is held out for reporting
(``--seed 100000``: the 50 reported worlds are 100000..100049). Nobody tunes on the reporting range.

Every spec carries its world's features (``options["world_features"]``: room count, the target
table's height and placement, clutter, object kind...), so ``capermoma report`` can break success,
placing and failure reasons down by them without reading the worlds again.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from capermoma_bt.experiments.results import TrialSpec, write_atomic
from capermoma_bt.lazy_modules import lazy_module

# the generator stands on scipy and the simulator's world model: imported when worlds are generated
worldgen = lazy_module("capermoma_bt.sim.worldgen", cache=False)

#: First world seed of the held-out reporting range; seeds below it are the development range.
REPORT_SEED = 100_000
#: Worlds of the ``generated`` campaign when ``--trials`` is not given.
DEFAULT_GENERATED_TRIALS = 10
#: Where the world files go when the caller names no folder.
DEFAULT_WORLDS_DIR = Path("results") / "generated" / "worlds"


def seed_range(world_seed: int) -> str:
    """``development`` or ``reporting`` (held out) for a world seed."""
    return "reporting" if world_seed >= REPORT_SEED else "development"


def generated_specs(
    *,
    trials: int | None,
    seed: int,
    tree: str,
    options: dict[str, Any],
    worlds_dir: Path | None,
    trial_seed: Callable[[int, str], int],
) -> list[TrialSpec]:
    """Generate the campaign's worlds (written to ``worlds_dir``) and return one spec per world.

    Args:
        trials: Number of worlds (default :data:`DEFAULT_GENERATED_TRIALS`).
        seed: The first world seed; world ``k`` has seed ``seed + k``.
        tree: The tree file every trial runs.
        options: Options for every spec (budgets, detector); the world's features are added.
        worlds_dir: Folder of the world files (default :data:`DEFAULT_WORLDS_DIR`).
        trial_seed: The campaign's seed function (sensor noise and sampling of each trial).
    """
    folder = Path(worlds_dir) if worlds_dir is not None else DEFAULT_WORLDS_DIR
    folder.mkdir(parents=True, exist_ok=True)
    specs = []
    for k in range(trials or DEFAULT_GENERATED_TRIALS):
        world_seed = seed + k
        world = worldgen.generate(worldgen.GenOptions(seed=world_seed))
        path = folder / f"gen-s{world_seed}.yaml"
        if not path.is_file() or path.read_text() != world.text:
            write_atomic(path, world.text)
        features = {**world.features, "seed_range": seed_range(world_seed)}
        trial_id = f"gen{world_seed:06d}-{features['object']}"
        specs.append(
            TrialSpec(
                campaign="generated",
                trial_id=trial_id,
                tree=tree,
                world=str(path),
                pose=0,
                object_label=None,
                seed=trial_seed(seed, f"gen-s{world_seed}"),
                variant="full",
                options={**options, "world_seed": world_seed, "world_features": features},
            )
        )
    return specs
