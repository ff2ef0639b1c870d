"""The experiment report's sections: a campaign's tables, the ablations, the detectors, every trial.

Each function returns Markdown lines; :mod:`capermoma_bt.experiments.report` puts them together.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Sequence

from capermoma_bt.experiments import thesis
from capermoma_bt.experiments.markdown import ms, num, reasons, table
from capermoma_bt.experiments.results import STAGES, THESIS_STAGES, TOTAL, TrialResult
from capermoma_bt.experiments.stats import (
    TO_GRASP,
    GroupKey,
    campaign_rank,
    detector_rank,
    group_stats,
    mean_std,
    result_detector,
    result_sensing,
    timed,
)
from capermoma_bt.robot.sensing import DEFAULT_SENSING


def _thesis_reasons(ref: thesis.ThesisReference) -> str:
    if ref.successes is None:
        return "not reported"
    counter = Counter(t.reason for t in ref.per_trial if not t.success)
    return reasons(counter) if ref.per_trial else "–"


def _stage_columns(groups: dict[GroupKey, list[TrialResult]]) -> list[str]:
    """The thesis' stages, plus ``place`` and ``other`` where any of our trials spent time in them."""
    extra = [
        s
        for s in STAGES
        if s not in THESIS_STAGES and any(r.stages[s].total_s > 0 for rs in groups.values() for r in rs)
    ]
    return [*THESIS_STAGES, *extra]


def campaign_section(
    title: str, groups: dict[GroupKey, list[TrialResult]], figures: list[tuple[str, str]]
) -> list[str]:
    stages = _stage_columns(groups)
    stats = {k: group_stats(v) for k, v in groups.items()}
    refs = {k: thesis.reference_for(k.world, k.variant, k.object_label) for k in groups}
    lines = [f"## {title}", ""]

    lines += ["### Stage times (s, mean ± std; ours = simulated + compute seconds)", ""]
    header = ["group", "n", *stages, "total"]
    rows = []
    for key, st in stats.items():
        rows.append([f"{key.label}: ours", str(st.n_timed), *(ms(st.stage[s]) for s in stages), ms(st.stage[TOTAL])])
        ref = refs[key]
        if ref is not None and ref.mean:
            std = ref.std or {}
            rows.append(
                [
                    f"{key.label}: thesis",
                    str(ref.trials),
                    *(ms((ref.mean[s], std.get(s, math.nan))) if s in ref.mean else "–" for s in stages),
                    ms((ref.mean[TOTAL], std.get(TOTAL, math.nan))),
                ]
            )
    lines += table(header, rows)

    lines += ["### Where our time went (s, mean ± std)", ""]
    lines += table(
        ["group", "simulated", "compute", "total", "wall clock"],
        [
            [k.label, ms(st.sim_total), ms(st.compute_total), ms(st.stage[TOTAL]), ms(st.wall)]
            for k, st in stats.items()
        ],
    )

    lines += ["### Outcomes", ""]
    rows = []
    for key, st in stats.items():
        ref = refs[key]
        thesis_success = (
            f"{ref.successes}/{ref.trials}"
            if ref is not None and ref.successes is not None
            else ("not reported" if ref is not None else "–")
        )
        rows.append(
            [
                key.label,
                f"{st.successes}/{st.n}",
                reasons(st.reasons),
                f"{st.placed}/{st.n}" if st.placed is not None else "–",
                thesis_success,
                _thesis_reasons(ref) if ref is not None else "–",
            ]
        )
    if any("grasped" in r.metrics for rs in groups.values() for r in rs):
        lines += [
            "Success is the thesis' criterion: the object held and lifted at least 5 cm off the table "
            "(ground truth). Placed: it then rests in the place region (our addition; the thesis did "
            "not place).",
            "",
        ]
    lines += table(
        [
            "group",
            "successes (ours)",
            "failure reasons (ours)",
            "placed (ours)",
            "successes (thesis)",
            "failure reasons (thesis)",
        ],
        rows,
    )

    lines += ["### Against the thesis and the oracle", ""]
    rows = []
    for key, st in stats.items():
        ref = refs[key]
        ours = st.stage[TO_GRASP][0]
        theirs = ref.mean.get(TOTAL) if ref is not None and ref.mean else None
        rows.append(
            [
                key.label,
                num(ours),
                num(theirs) if theirs else "–",
                num(ours / theirs) if theirs and math.isfinite(ours) else "–",
                ms(st.oracle),
                ms(st.over_oracle),
            ]
        )
    lines += [
        "Totals up to the lift (the thesis' total ends there, and so does the oracle's bound); our place "
        "stage, which the thesis did not have, is left out here.",
        "",
    ]
    lines += table(
        [
            "group",
            "total to the lift, ours (s)",
            "total thesis (s)",
            "ours / thesis",
            "oracle bound (s)",
            "ours / oracle",
        ],
        rows,
    )
    for caption, rel in figures:
        lines += [f"![{caption}]({rel})", "", f"*{caption}*", ""]
    return lines


def gaze_ablation_lines(full: list[TrialResult], no_gaze: list[TrialResult]) -> list[str]:
    with_gaze = mean_std([r.stages["mapping"].total_s for r in timed(full)])
    without = mean_std([r.stages["mapping"].total_s for r in timed(no_gaze)])
    ref_full, ref_ng = thesis.EXP1["scenario2"].mean["mapping"], thesis.ABLATION_NO_GAZE.mean["mapping"]
    ours_cut = 1.0 - with_gaze[0] / without[0] if without[0] and math.isfinite(without[0]) else math.nan
    lines = ["### Gaze ablation: mapping time, scenario 2", ""]
    lines += table(
        ["", "with gaze (s)", "without gaze (s)", "saved by gaze"],
        [
            ["ours", ms(with_gaze), ms(without), f"{num(100 * ours_cut, 0)} %"],
            ["thesis", num(ref_full), num(ref_ng), f"{num(100 * (1 - ref_full / ref_ng), 0)} %"],
        ],
    )
    return lines


def reachability_lines(full: list[TrialResult], no_reach: list[TrialResult]) -> list[str]:
    t_ok = sum(ok for ok, _ in thesis.ABLATION_NO_REACHABILITY_OUTCOMES)
    t_n = len(thesis.ABLATION_NO_REACHABILITY_OUTCOMES)
    ref = thesis.EXP1["scenario2"]
    lines = ["### Reachability ablation: success rate, scenario 2", ""]
    lines += table(
        ["", "with reachability", "without reachability"],
        [
            [
                "ours",
                f"{sum(r.succeeded for r in full)}/{len(full)}" if full else "–",
                f"{sum(r.succeeded for r in no_reach)}/{len(no_reach)}",
            ],
            ["thesis", f"{ref.successes}/{len(ref.trials)}", f"{t_ok}/{t_n}"],
        ],
    )
    return lines


def detector_line(results: Sequence[TrialResult]) -> str:
    """Which detector each group used (the learned one with its weights' hash)."""
    parts = []
    for name in sorted({result_detector(r) for r in results}, key=lambda n: (detector_rank(n), n)):
        hashes = sorted(
            {
                str(r.metrics.get("detector_weights_sha256"))
                for r in results
                if result_detector(r) == name and r.metrics.get("detector_weights_sha256")
            }
        )
        what = {
            "learned": "learned (our network, trained on our renders; the headline)",
            "oracle": "oracle (ground-truth segmentation: an upper bound)",
            "color": "color (colour thresholds: a baseline)",
        }.get(name, name)
        if hashes:
            what += f", weights sha256 {', '.join(h[:12] for h in hashes)}"
        parts.append(what)
    sensings = sorted({result_sensing(r) for r in results} - {DEFAULT_SENSING})
    sensing = (
        f" Sensing is {DEFAULT_SENSING} (docs/robot.md) except in the groups labelled 'sensing ...', "
        f"the named ablations ({', '.join(sensings)})."
        if sensings
        else f" Sensing is {DEFAULT_SENSING} in every group (docs/robot.md)."
    )
    return "Detectors, in brackets after each group: " + "; ".join(parts) + "." + sensing


def trial_table(results: Sequence[TrialResult]) -> list[str]:
    rows = []
    for r in sorted(results, key=lambda r: (campaign_rank(r.spec.campaign), r.spec.trial_id)):
        oracle = r.metrics.get("oracle_lower_bound_s")
        rows.append(
            [
                r.spec.campaign,
                r.spec.trial_id,
                result_detector(r),
                str(r.spec.seed),
                r.outcome,
                r.failure_reason or "",
                *(num(r.stages[s].total_s) for s in THESIS_STAGES),
                num(r.total.total_s),
                num(r.total.sim_s),
                num(r.total.compute_s),
                num(r.wall_s, 1),
                num(float(oracle)) if oracle else "–",
            ]
        )
    return table(
        [
            "campaign",
            "trial",
            "detector",
            "seed",
            "outcome",
            "reason",
            *THESIS_STAGES,
            "total",
            "sim",
            "compute",
            "wall",
            "oracle",
        ],
        rows,
    )


def reproduce_lines(results: Sequence[TrialResult]) -> list[str]:
    """Each trial's ``capermoma run`` line (those whose trial function records one)."""
    with_line = [
        r for r in sorted(results, key=lambda r: (campaign_rank(r.spec.campaign), r.spec.trial_id)) if r.run_command
    ]
    if not with_line:
        return []
    lines = [
        "",
        "## Reproducing a trial",
        "",
        "Each line runs that trial again, tick for tick (same seed, same settings), with `capermoma run`:",
        "",
        "```sh",
    ]
    lines += [f"{r.run_command}   # {r.spec.trial_id}: {r.outcome}" for r in with_line]
    return lines + ["```", ""]
