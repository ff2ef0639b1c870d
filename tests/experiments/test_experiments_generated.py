"""The ``generated`` campaign: world files written before the trials, features carried, report by feature."""

from __future__ import annotations

from capermoma_bt.experiments import campaign as cmp
from capermoma_bt.experiments import report, report_generated
from capermoma_bt.experiments.generated import REPORT_SEED, seed_range
from capermoma_bt.experiments.results import TrialResult, save_result
from capermoma_bt.experiments.settings import TrialSettings, run_command
from capermoma_bt.sim.world_file import load_world


def test_generated_campaign_writes_valid_worlds_with_their_features(tmp_path):
    specs = cmp.build_campaign(
        "generated",
        trials=3,
        seed=40,
        resolve_tree=lambda n: f"trees/{n}",
        worlds_dir=tmp_path / "worlds",
        options={"sim_budget_s": 300.0},
    )
    assert [s.options["world_seed"] for s in specs] == [40, 41, 42]
    for s in specs:
        assert s.campaign == "generated" and s.variant == "full" and s.tree == "trees/capermoma.xml"
        assert s.pose == 0 and s.object_label is None and s.options["sim_budget_s"] == 300.0
        spec = load_world(s.world)
        f = s.options["world_features"]
        assert f["seed_range"] == "development" and f["rooms"] == len(spec.rooms)
        assert spec.target.kind.label in s.trial_id
    # the same seeds give the same worlds and specs; a resumed campaign finds them unchanged
    again = cmp.build_campaign(
        "generated",
        trials=3,
        seed=40,
        resolve_tree=lambda n: f"trees/{n}",
        worlds_dir=tmp_path / "worlds",
        options={"sim_budget_s": 300.0},
    )
    assert [a.to_dict() for a in again] == [s.to_dict() for s in specs]
    assert seed_range(REPORT_SEED) == "reporting" and seed_range(REPORT_SEED - 1) == "development"
    # the features describe the trial and do not shape it: its settings and run line read past them
    for s in specs:
        assert TrialSettings.from_options(s.options).max_sim_time == 300.0
        assert "world_features" not in run_command(s) and f"gen-s{s.options['world_seed']}.yaml" in run_command(s)


def test_report_breaks_generated_results_down_by_world_feature(tmp_path):
    root = tmp_path / "generated"
    specs = cmp.build_campaign(
        "generated", trials=4, seed=REPORT_SEED, resolve_tree=lambda n: f"trees/{n}", worlds_dir=root / "worlds"
    )
    outcomes = [
        ("success", "", True, ""),
        ("success", "", False, "place_unreachable: no base pose reaches it"),
        ("failure", "unreachable: none of the 10 approach goals is reachable", False, ""),
        ("success", "", True, ""),
    ]
    for spec, (outcome, reason, placed, place_failure) in zip(specs, outcomes, strict=True):
        metrics = {"grasped": outcome == "success", "placed": placed}
        if place_failure:
            metrics["place_failure"] = place_failure
        save_result(
            TrialResult(spec=spec, outcome=outcome, failure_reason=reason, metrics=metrics), cmp.result_path(root, spec)
        )
    text = report.write_report(root).read_text()
    assert "Generated worlds" in text and "### By world feature" in text
    assert f"world seeds {REPORT_SEED}..{REPORT_SEED + 3} (reporting range); lifted 3/4, placed 2/4" in text
    for title in ("room count", "target table height", "target table against a wall", "clutter", "object kind"):
        assert f"#### {title}" in text
    rooms = {s.options["world_features"]["rooms"] for s in specs}
    section = text.split("#### room count")[1].split("####")[0]
    assert all(f"| {n} |" in section for n in rooms)
    # the failed world's row names the class of its failure, the unplaced one's its place failure
    kinds = text.split("#### object kind")[1].split("####")[0]
    row = next(
        line for line in kinds.splitlines() if line.startswith(f"| {specs[2].options['world_features']['object']} |")
    )
    assert "unreachable" in row
    assert "place: place_unreachable" in kinds
    assert report_generated.failure_class("timeout: sim-time budget spent") == "timeout"
