"""The report's fault section: success per fault beside the fault-free run."""

from __future__ import annotations

from capermoma_bt.experiments.results import TrialResult, TrialSpec
from capermoma_bt.experiments.stats import group_key
from capermoma_bt.faults.report import fault_label, fault_lines


def result(world: str, fault: str, outcome: str, placed: bool = True, reason: str = "") -> TrialResult:
    options = {"faults": fault} if fault else {}
    spec = TrialSpec(
        campaign="faults",
        trial_id=f"{world}-pose0-apple-{fault.split(':')[0] or 'none'}-r0",
        tree="trees/capermoma.xml",
        world=world,
        seed=11,
        options=options,
    )
    metrics = {"placed": placed, "detector": "color", "sensing": "honest"}  # as run_trial records it
    if fault:
        metrics.update(
            {
                "faults": fault,
                "fault_counts": {fault.split(":")[0]: 3},
                "fault_events": ["1.00 s wheel_slip: something"],
            }
        )
    return TrialResult(spec=spec, outcome=outcome, failure_reason=reason, metrics=metrics)


def test_no_section_without_faults():
    assert fault_lines([result("scenario1", "", "success")]) == []


def test_the_section_shows_each_fault_beside_the_reference():
    results = [
        result("scenario1", "", "success"),
        result("scenario2", "", "success"),
        result("scenario1", "wheel_slip:loss=0.3", "success", placed=False),
        result("scenario2", "wheel_slip:loss=0.3", "failure", placed=False, reason="target_lost: not seen for 10 s"),
    ]
    text = "\n".join(fault_lines(results))
    assert "## Faults" in text
    assert "| none (reference) | 2 | 2/2 (100 %) | 2/2 | – |" in text
    assert "| `wheel_slip:loss=0.3` | 2 | 1/2 (50 %) | 0/2 | 1 | target_lost ×1 | wheel_slip 6x |" in text
    assert "| wheel_slip | 1/1 | 0/1 |" in text  # per scenario
    assert "scenario2-pose0-apple-wheel_slip-r0 | failure | target_lost: not seen for 10 s" in text


def test_trials_under_faults_are_groups_of_their_own():
    plain, slipped = result("scenario1", "", "success"), result("scenario1", "wheel_slip:loss=0.3", "success")
    assert fault_label(slipped) == "wheel_slip" and fault_label(plain) == ""
    assert group_key(plain) != group_key(slipped)
    assert "wheel_slip" in group_key(slipped).label and group_key(plain).variant == "full"
