"""Make the fake trial module importable here and in spawned worker processes (they copy sys.path)."""

import sys
from pathlib import Path

import pytest

HERE = str(Path(__file__).resolve().parent)
if HERE not in sys.path:
    sys.path.insert(0, HERE)

FAKE_TRIAL_FN = "capermoma_fake_trial:run_trial_spec"


@pytest.fixture
def fake_trial_fn() -> str:
    return FAKE_TRIAL_FN
