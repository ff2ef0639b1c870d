from __future__ import annotations

import numpy as np
import pytest

from capermoma_bt.reachability.reachability_map import ReachabilityMap, build_reachability_map


@pytest.fixture(scope="session")
def small_map() -> ReachabilityMap:
    return build_reachability_map(100_000, rng=np.random.default_rng(7))


@pytest.fixture(scope="session")
def shipped_map() -> ReachabilityMap:
    from capermoma_bt.reachability.store import default_map

    return default_map()
