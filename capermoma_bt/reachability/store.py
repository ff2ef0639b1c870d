"""Where the default reachability map comes from: shipped, cached, or built once.

:func:`default_map` looks, in order, for

1. the map shipped with the package, ``capermoma_bt/data/hsrb_reachability.npz``;
2. a cached build, ``$CAPERMOMA_CACHE`` or ``~/.cache/capermoma_bt``, file
   ``hsrb_reachability_<urdf-hash>.npz``;

and accepts one only if it was built from the current kinematics (a SHA-256 of the joint table
is stored in the map's meta). Otherwise it builds the map (1.5 million samples, about
15 s) and caches it.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numpy as np

from capermoma_bt.reachability.reachability_map import ReachabilityMap, build_reachability_map
from capermoma_bt.robot.hsrb_model import JOINTS

DEFAULT_SAMPLES = 1_500_000
DEFAULT_SEED = 0
SHIPPED_MAP = Path(__file__).resolve().parent.parent / "data" / "hsrb_reachability.npz"


def model_hash() -> str:
    """SHA-256 (first 16 hex digits) of the arm's kinematics the map depends on.

    Only the joints' frames, axes, types and limits enter (not the links' shapes), so a change of
    the model's primitives does not invalidate the map.
    """
    text = repr([(j.name, j.type, j.parent, j.child, j.xyz, j.rpy, j.axis, j.lower, j.upper) for j in JOINTS])
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def cache_dir() -> Path:
    """``$CAPERMOMA_CACHE`` or ``~/.cache/capermoma_bt``."""
    env = os.environ.get("CAPERMOMA_CACHE")
    return Path(env) if env else Path.home() / ".cache" / "capermoma_bt"


def cached_map_path() -> Path:
    return cache_dir() / f"hsrb_reachability_{model_hash()}.npz"


def build_and_save(
    path: Path, num_samples: int = DEFAULT_SAMPLES, seed: int = DEFAULT_SEED, show_progress: bool = False
) -> ReachabilityMap:
    """Build a map, stamp it with the model hash and seed, save it to ``path``."""
    rmap = build_reachability_map(num_samples, rng=np.random.default_rng(seed), show_progress=show_progress)
    rmap.meta["model_hash"] = model_hash()
    rmap.meta["seed"] = seed
    rmap.save(path)
    return rmap


def default_map(show_progress: bool = False) -> ReachabilityMap:
    """The reachability map of the current model (shipped, cached, or built now and cached)."""
    wanted = model_hash()
    for candidate in (SHIPPED_MAP, cached_map_path()):
        if candidate.exists():
            try:
                rmap = ReachabilityMap.load(candidate)
            except (ValueError, OSError, KeyError):
                continue
            if rmap.meta.get("model_hash") == wanted:
                return rmap
    return build_and_save(cached_map_path(), show_progress=show_progress)
