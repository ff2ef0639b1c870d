"""The report: thesis-style tables beside the thesis' numbers, figures, and the results section."""

import math
import re
from pathlib import Path

import capermoma_fake_trial
import pytest

from capermoma_bt.errors import UserError
from capermoma_bt.experiments import campaign as cmp
from capermoma_bt.experiments import report, stats, thesis
from capermoma_bt.experiments.results import StageTime, TrialResult, save_result
from capermoma_bt.robot.sensing import DEFAULT_SENSING

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def write_campaign(root: Path, name: str, **build) -> list[TrialResult]:
    """A fake campaign's results, written as the runner writes them (in-process: no workers needed)."""
    results = []
    build["options"] = {"sensing": DEFAULT_SENSING, **build.get("options", {})}  # as `bench` records it in every spec
    for spec in cmp.build_campaign(name, resolve_tree=lambda n: f"trees/{n}", **build):
        artefacts = root / name / "artefacts" / spec.trial_id
        artefacts.mkdir(parents=True, exist_ok=True)
        result = capermoma_fake_trial.run_trial_spec(spec, artefacts)
        save_result(result, cmp.result_path(root / name, spec))
        results.append(result)
    return results


def test_sample_std_matches_the_thesis_tables():
    exploration = [t.times["exploration"] for t in thesis.EXP1["scenario1"].trials]
    mean, std = stats.mean_std(exploration)
    assert (round(mean, 2), round(std, 2)) == (
        thesis.EXP1["scenario1"].mean["exploration"],
        thesis.EXP1["scenario1"].std["exploration"],
    )
    assert math.isnan(stats.mean_std([3.0])[1])


def test_thesis_data_agrees_with_its_own_averages():
    for group in [*thesis.EXP1.values(), thesis.ABLATION_NO_GAZE]:
        for column in thesis.STAGE_COLUMNS:
            values = [t.times[column] for t in group.trials]
            assert abs(sum(values) / len(values) - group.mean[column]) < 0.01, (group.label, column)
    assert sum(g.successes for g in thesis.EXP1.values()) == thesis.EXP1_SUCCESSES[0] == 14
    assert thesis.reference_for("scenario2", "no_reachability", "apple").successes == 1
    assert thesis.reference_for("scenario2", "full", "coffee_cup").mean["total"] == 101.67
    assert thesis.reference_for("kitchen", "full", "apple") is None


def test_report_tables_and_figures_from_fake_campaigns(tmp_path):
    root = tmp_path / "results"
    exp1 = write_campaign(root, "exp1")
    write_campaign(root, "exp2", include_reference=False)
    write_campaign(root, "exp3")
    # one crashed trial: counted in the outcomes, left out of the times
    crashed = TrialResult(
        spec=exp1[0].spec.__class__(**{**exp1[0].spec.to_dict(), "trial_id": "crashed"}),
        outcome="error",
        failure_reason="crash: ValueError: boom",
        stages={"exploration": StageTime(999.0, 0.0)},
    )
    save_result(crashed, root / "exp1" / "trials" / "crashed.json")

    out = report.write_report(root)
    text = out.read_text()
    assert out == root / "REPORT.md"
    s1 = [r for r in exp1 if r.spec.world == "scenario1"]
    mean, std = stats.mean_std([r.total.total_s for r in s1])
    assert "| Scenario 1 [oracle]: ours | 5 |" in text
    assert re.search(rf"\| Scenario 1 \[oracle\]: ours \| 5 \|.*\| {mean:.2f} ± {std:.2f} \|", text)
    assert (
        "| Scenario 1 [oracle]: thesis | 5 | 1.03 ± 0.04 | 16.79 ± 6.32 | 5.81 ± 3.07 | 23.53 ± 11.98 | 50.25 ± 13.78 | "
        "97.42 ± 21.89 |" in text
    )
    assert "| Scenario 1 [oracle] | 5/6 | crash: ValueError: boom | – | 5/5 | none |" in text
    assert (
        "| Scenario 4 [oracle] | 5/5 | none | – | 2/5 | Instance ID problem and mapping fail (×2); Wrong pose and grasp "
        "planning failed |" in text
    )
    assert (
        "| Scenario 2, no reachability [oracle] | 1/5 | base hit the table (×4) | – | 1/5 | Target object unreachable (×2); "
        "Base hitting the table (×2) |" in text
    )
    assert "| Scenario 2, mustard bottle [oracle] | 1/1 |" in text
    ratio = stats.mean_std([r.total.total_s / r.metrics["oracle_lower_bound_s"] for r in s1])
    assert f"{ratio[0]:.2f} ± {ratio[1]:.2f} |" in text
    # the gaze ablation takes the full system from exp1, since exp2 ran without it
    s2_full = [r.stages["mapping"].total_s for r in exp1 if r.spec.world == "scenario2"]
    assert f"| ours | {stats.mean_std(s2_full)[0]:.2f} ± " in text
    assert "| thesis | 15.44 | 85.90 | 82 % |" in text
    assert "| thesis | 3/5 | 1/5 |" in text
    assert "![exp1: stage times" in text and "(figures/gaze_ablation.png)" in text
    figures = sorted(p.name for p in (root / "figures").iterdir())
    assert figures == [
        "gaze_ablation.png",
        "stage_bars_exp1.png",
        "stage_bars_exp2.png",
        "stage_bars_exp3.png",
        "success_exp1.png",
        "success_exp2.png",
        "success_exp3.png",
    ]
    for name in figures:
        data = (root / "figures" / name).read_bytes()
        assert data.startswith(PNG_MAGIC) and len(data) > 10_000


def test_exp2_report_alone_finds_exp1s_reference_beside_it(tmp_path):
    root = tmp_path / "results"
    write_campaign(root, "exp1")
    write_campaign(root, "exp2", include_reference=False)
    text = report.write_report(root / "exp2").read_text()
    assert "### Gaze ablation" in text and "| ours | – |" not in text
    assert "## Experiment 1" not in text


def test_results_md_section_is_regenerated_with_the_commit(tmp_path, monkeypatch):
    root = tmp_path / "results"
    write_campaign(root, "exp3")
    md = tmp_path / "docs" / "results.md"
    md.parent.mkdir()
    md.write_text(f"# Results\n\nintro stays\n\n{report.RESULTS_BEGIN}\nold numbers\n{report.RESULTS_END}\n\nfooter\n")
    monkeypatch.setattr(report, "git_commit", lambda cwd=None: "0123abc")
    report.write_results_md(root, md)
    text = md.read_text()
    assert text.startswith("# Results\n\nintro stays\n") and text.endswith("footer\n")
    assert "old numbers" not in text and "commit `0123abc`" in text
    assert "## capermoma_bt: experiment report" in text and "\n# capermoma" not in text
    assert "(results/stage_bars_exp3.png)" in text and (md.parent / "results" / "stage_bars_exp3.png").is_file()
    report.write_results_md(root, md)  # again: still one section
    assert md.read_text().count(report.RESULTS_BEGIN) == 1
    md.write_text("no markers\n")
    with pytest.raises(UserError, match="has no results markers"):
        report.write_results_md(root, md)


def test_report_of_an_empty_or_missing_directory_is_a_user_error(tmp_path):
    with pytest.raises(UserError, match="holds no trial results"):
        stats.load_results(tmp_path)
    with pytest.raises(UserError, match="no such file or directory"):
        stats.load_results(tmp_path / "missing")


def test_the_shipped_results_template_can_be_regenerated(tmp_path, monkeypatch):
    root = tmp_path / "results"
    write_campaign(root, "exp3")
    template = Path(__file__).resolve().parents[2] / "docs" / "results.md"
    md = tmp_path / "results.md"
    md.write_text(template.read_text())
    monkeypatch.setattr(report, "git_commit", lambda cwd=None: "feedbeef")
    from capermoma_bt.cli import main

    assert main(["report", str(root), "--out", str(tmp_path / "R.md"), "--results-md", str(md)]) == 0
    text = md.read_text()
    assert "No results yet" not in text and "commit `feedbeef`" in text
    assert text.startswith(template.read_text().partition(report.RESULTS_BEGIN)[0])


def test_groups_are_labelled_by_detector_with_the_learned_one_first(tmp_path):
    from dataclasses import replace

    root = tmp_path / "results"
    oracle = write_campaign(root, "exp3")
    learned_dir = root / "exp3" / "trials"
    for r in oracle:
        learned = replace(
            r,
            spec=r.spec.__class__(**{**r.spec.to_dict(), "trial_id": r.spec.trial_id + "-learned"}),
            metrics={**r.metrics, "detector": "learned", "detector_weights_sha256": "ab" * 32},
        )
        save_result(learned, learned_dir / f"{learned.spec.trial_id}.json")
    text = report.write_report(root).read_text()
    assert "learned (our network, trained on our renders; the headline), weights sha256 abababababab" in text
    assert "oracle (ground-truth segmentation: an upper bound)" in text
    learned_row = text.index("| Scenario 2, mustard bottle [learned] | 1/1 |")
    oracle_row = text.index("| Scenario 2, mustard bottle [oracle] | 1/1 |")
    assert learned_row < oracle_row
    assert stats.result_detector(oracle[0]) == "oracle"


def test_a_results_root_takes_campaigns_one_level_down(tmp_path):
    """``bench exp3 --detector color --out results/color`` writes results/color/exp3: the root's report has it."""
    root = tmp_path / "results"
    top = write_campaign(root, "exp3")
    nested = write_campaign(root / "color", "exp3")
    loaded = stats.load_results(root)
    assert len(loaded) == len(top) + len(nested)
    assert sorted(r.spec.trial_id for r in loaded) == sorted(r.spec.trial_id for r in [*top, *nested])
    assert len(stats.load_results(root / "color")) == len(nested)


def test_the_sensing_ablation_is_a_group_of_its_own_beside_the_default(tmp_path):
    """``bench exp3 --sensing ideal --out results/ideal`` beside the default run: both groups, each labelled."""
    root = tmp_path / "results"
    honest = write_campaign(root, "exp3")
    ideal = write_campaign(root / "ideal", "exp3", options={"sensing": "ideal"})
    assert {stats.result_sensing(r) for r in honest} == {"honest"}
    assert {stats.result_sensing(r) for r in ideal} == {"ideal"}
    keys = stats.group_results([*honest, *ideal])
    labels = [k.label for k in keys]
    assert "Scenario 2, mustard bottle [oracle]" in labels
    assert "Scenario 2, sensing ideal, mustard bottle [oracle]" in labels
    assert len(keys) == 2 * len(stats.group_results(honest))
    text = report.write_report(root).read_text()
    assert "except in the groups labelled 'sensing ...', the named ablations (ideal)" in text
    assert "| Scenario 2, sensing ideal, mustard bottle [oracle] | 1/1 |" in text


def test_ablations_compare_within_one_detector_and_sensing(tmp_path):
    """exp2 under honest and under ideal sensing side by side: each ablation is compared with its own full system."""
    root = tmp_path / "results"
    honest = write_campaign(root, "exp2")
    ideal = write_campaign(root / "ideal", "exp2", options={"sensing": "ideal"})
    text = report.write_report(root).read_text()
    assert "**[oracle]**: these ablations" in text and "**[oracle, sensing ideal]**: these ablations" in text
    for tag, results in (("oracle_honest", honest), ("oracle_ideal", ideal)):
        assert (root / "figures" / f"gaze_ablation_{tag}.png").read_bytes().startswith(PNG_MAGIC)
        full = [r.stages["mapping"].total_s for r in results if r.spec.variant == "full"]
        no_gaze = [r.stages["mapping"].total_s for r in results if r.spec.variant == "no_gaze"]
        assert f"| ours | {stats.mean_std(full)[0]:.2f} ± " in text
        assert f"| {stats.mean_std(no_gaze)[0]:.2f} ± " in text
