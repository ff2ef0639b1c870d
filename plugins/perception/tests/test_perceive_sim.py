"""The perceive tree in the simulator: it finds, approaches and maps the target, not a decoy."""

import json

import pytest

from capermoma_bt.experiments.trial import run_trial


@pytest.mark.slow
def test_perceive_maps_the_apple_in_scenario1(tmp_path):
    result = run_trial(
        "perceive", "scenario1", pose=0, seed=0, out_dir=tmp_path, max_sim_time=120.0, oracle_bound=False
    )
    assert result.outcome == "success", result.failure_reason
    assert result.metrics["mapped_object"] == "apple"
    assert result.metrics["mapped_offset_m"] < 0.05
    assert result.stages["mapping"].sim_s > 0
    for key in ("tick_log", "map_png", "result_json"):
        assert (tmp_path / result.artefacts[key].split("/")[-1]).exists()
    stored = json.loads((tmp_path / result.artefacts["result_json"].split("/")[-1]).read_text())
    assert stored["outcome"] == "success"
    # the CSV row in the thesis' columns
    header = (tmp_path / "trials.csv").read_text().splitlines()[0]
    assert header.startswith("run_number,exploration_time,mapping_time,placement_time,navigation_time,grasp_time")


@pytest.mark.slow
def test_false_positives_misses_and_the_decoy_table_do_not_fool_it(tmp_path):
    result = run_trial(
        "perceive",
        "scenario4",
        pose=0,
        seed=3,
        out_dir=tmp_path,
        max_sim_time=300.0,
        detector="oracle",
        detector_params={"false_positive_rate": 0.3, "miss_rate": 0.2},
        oracle_bound=False,
    )
    assert result.outcome == "success", result.failure_reason
    assert result.metrics["mapped_object"] == "apple"
