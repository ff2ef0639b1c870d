"""The pipeline under utility-based arbitration: the approach starts before exploring has confirmed."""

import json

import pytest

from capermoma_bt.experiments.trial import run_trial


@pytest.mark.slow
def test_utility_tree_switches_to_the_approach_early_and_grasps(tmp_path):
    result = run_trial(
        "capermoma_utility", "scenario1", pose=0, seed=0, out_dir=tmp_path, max_sim_time=300.0, oracle_bound=False
    )
    assert result.outcome == "success", result.failure_reason
    changes = []
    for line in (tmp_path / result.artefacts["tick_log"].split("/")[-1]).read_text().splitlines():
        record = json.loads(line)
        if record.get("type") == "tick":
            changes += [(c["node"], c["to"]) for c in record["changes"]]
    explore = [to for node, to in changes if node.endswith("ExploreOrApproach/Explore")]
    # Explore was halted (RUNNING -> INVALID) when the approach became the more useful child
    assert explore[:2] == ["RUNNING", "INVALID"]
    assert ("CaPerMoMa/MappedOrMap/TargetMapped", "SUCCESS") in changes
