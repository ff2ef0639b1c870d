"""Shared fixtures of the planning tests."""

from __future__ import annotations

import pytest

from capermoma_bt.planning.kinematics import HsrKinematics


@pytest.fixture(scope="session")
def kin() -> HsrKinematics:
    return HsrKinematics()
