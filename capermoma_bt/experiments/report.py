"""``capermoma report``: thesis-style tables and figures from campaign results, beside the thesis' numbers.

Reads the result files of one campaign directory (``results/exp1``) or of all campaigns under a root
(``results/``), groups the trials by campaign, world, variant and object, and writes a Markdown report
with:

* stage times, mean ± standard deviation per group (the sample std, n - 1, as the thesis' tables),
  ours beside the thesis';
* the split of our total into simulated and compute seconds, and wall-clock time;
* outcomes: successes and failure reasons per group, ours beside the thesis';
* our total over the thesis' and over the oracle's lower bound (where trials recorded one);
* the gaze ablation (mapping with and without gaze) and the reachability ablation;
* figures (PNG): stage bars with error bars per scenario (like thesis Fig. 5.3), the gaze ablation
  (like Fig. 5.18), success by group.

Stage times are averaged over the trials that ran to their end (``success`` or ``failure``); trials
that ended in an ``error`` (a crash, a dead worker, the wall budget) count in the outcomes only, since
their times stop wherever the crash happened.

The sections' tables are in :mod:`~capermoma_bt.experiments.report_sections` (and
:mod:`~capermoma_bt.experiments.report_generated` for generated worlds), their cells in
:mod:`~capermoma_bt.experiments.markdown`; this module puts them together and writes the files.
"""

from __future__ import annotations

import re
import subprocess
from collections import defaultdict
from collections.abc import Sequence
from datetime import datetime, timezone
from pathlib import Path

from capermoma_bt.errors import UserError
from capermoma_bt.experiments import plots, thesis
from capermoma_bt.experiments.localisation_report import localisation_lines
from capermoma_bt.experiments.profiling import speed_section
from capermoma_bt.experiments.report_generated import generated_lines
from capermoma_bt.experiments.report_sections import (
    campaign_section,
    detector_line,
    gaze_ablation_lines,
    reachability_lines,
    reproduce_lines,
    trial_table,
)
from capermoma_bt.experiments.results import TrialResult, write_atomic
from capermoma_bt.experiments.stats import (
    campaign_rank,
    detector_rank,
    group_results,
    load_results,
    result_detector,
    result_sensing,
)
from capermoma_bt.faults.report import fault_lines
from capermoma_bt.robot.sensing import DEFAULT_SENSING

CAMPAIGN_TITLES = {
    "exp1": "Experiment 1: four scenarios, five poses of the apple",
    "exp2": "Experiment 2: ablations on scenario 2",
    "exp3": "Experiment 3: other objects (scenario 2, thesis pose 3 = our pose index 2)",
    "random": "Random layouts",
    "perceive": "The perception half (trees/perceive.xml) on Experiment 1's combinations",
    "perceive_gaze": "The perception half with and without gaze (scenario 2)",
    "utility": "Experiment 1 with utility-based arbitration (trees/capermoma_utility.xml)",
    "generated": "Generated worlds: the full pipeline on worlds nobody tuned for",
    "faults": "Fault injection: Experiment 1's scenarios, fault-free and under each fault (docs/faults.md)",
}
RESULTS_BEGIN = "<!-- capermoma-results:begin (written by `capermoma report --results-md`; do not edit) -->"
RESULTS_END = "<!-- capermoma-results:end -->"


def git_commit(cwd: Path | None = None) -> str:
    """``git rev-parse HEAD`` (with ``+dirty`` when tracked files changed), or ``unknown``."""
    try:
        head = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=cwd, capture_output=True, text=True, check=True, timeout=10
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=cwd,
            capture_output=True,
            text=True,
            check=True,
            timeout=10,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return head + ("+dirty" if dirty else "")


def render_report(
    results: Sequence[TrialResult],
    fig_dir: Path,
    fig_link: str,
    *,
    source: str,
    commit: str | None = None,
    heading_level: int = 1,
    reference: Sequence[TrialResult] = (),
) -> str:
    """The report's Markdown; figures are written to ``fig_dir`` and linked as ``fig_link/NAME.png``.

    Args:
        results: the trials to report.
        fig_dir: where the PNG files go (created).
        fig_link: the figures' folder as the Markdown file links it (relative to the report).
        source: where the results came from (shown in the report).
        commit: the code's commit (shown); None leaves it out.
        heading_level: 1 for a report of its own, 2 or more to embed it in another document.
        reference: more results used only as the ablations' full-system reference (exp1's scenario-2
            trials when exp2 did not run them itself); they get no section of their own.
    """
    fig_dir.mkdir(parents=True, exist_ok=True)
    by_campaign: dict[str, list[TrialResult]] = defaultdict(list)
    for r in results:
        by_campaign[r.spec.campaign].append(r)
    campaigns = sorted(by_campaign, key=campaign_rank)

    lines = ["# capermoma_bt: experiment report", ""]
    when = datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    meta = [f"{len(results)} trials from `{source}`", f"campaigns: {', '.join(campaigns)}", f"made {when}"]
    if commit:
        meta.insert(0, f"commit `{commit}`")
    lines += [
        "; ".join(meta) + ".",
        "",
        "Our times are simulated seconds (the robot moving at the real HSR's limits) plus compute seconds "
        "(what a real robot would wait for); the thesis measured wall-clock time in Gazebo. Std is the "
        "sample standard deviation (n − 1). Stage times count trials that ran to their end; trials that "
        "ended in an error count in the outcomes only.",
        "",
        f"Thesis numbers: {thesis.SOURCE}.",
        "",
    ]
    lines += [detector_line(results), ""]

    for campaign in campaigns:
        groups = group_results(by_campaign[campaign])
        figures = []
        name = f"stage_bars_{campaign}.png"
        plots.stage_bars(groups, fig_dir / name, title=CAMPAIGN_TITLES.get(campaign, campaign))
        figures.append(
            (
                f"{campaign}: stage times per group, ours (simulated + compute) beside the thesis "
                "(cf. thesis Fig. 5.3)",
                f"{fig_link}/{name}",
            )
        )
        name = f"success_{campaign}.png"
        plots.success_bars(groups, fig_dir / name, title=f"{campaign}: grasp success")
        figures.append((f"{campaign}: success by group, ours beside the thesis", f"{fig_link}/{name}"))
        lines += campaign_section(CAMPAIGN_TITLES.get(campaign, f"Campaign {campaign}"), groups, figures)
        if campaign == "generated":
            lines += generated_lines(by_campaign[campaign])

    # The ablations compare with the full system on scenario 2: from exp2 itself or from exp1.
    pool = [
        r
        for r in [*results, *reference]
        if r.spec.campaign != "random"
        and r.spec.scenario == "scenario2"
        and (r.spec.object_label or "apple") == "apple"
    ]
    # each ablation compares with the full system of the same detector and sensing (results/ may hold several)
    ablations = ("no_gaze", "no_reachability", "perceive_no_gaze")
    configs = sorted(
        {(result_detector(r), result_sensing(r)) for r in pool if r.spec.variant in ablations},
        key=lambda c: (detector_rank(c[0]), c[0], c[1] != DEFAULT_SENSING, c[1]),
    )
    if configs:
        lines += ["## Ablations (scenario 2)", ""]
    for detector, sensing in configs:
        same = [r for r in pool if (result_detector(r), result_sensing(r)) == (detector, sensing)]
        tag = "" if len(configs) == 1 else f"_{detector}_{sensing}".replace(",", "_")
        what = detector if sensing == DEFAULT_SENSING else f"{detector}, sensing {sensing}"
        if len(configs) > 1:
            lines += [
                f"**[{what}]**: these ablations and the full system they compare with ran with this detector and sensing.",
                "",
            ]
        lines += _ablation_lines(same, fig_dir, fig_link, tag)

    lines += fault_lines(results)  # success per fault beside the fault-free run, when any trial had faults
    lines += localisation_lines(results)  # estimated against true base pose, when any trial ran --sensing odometry
    lines += ["## All trials (s)", ""] + trial_table(results)
    lines += reproduce_lines(results)
    text = "\n".join(lines).rstrip() + "\n"
    if heading_level > 1:
        text = re.sub(r"^(#+) ", lambda m: "#" * (len(m.group(1)) + heading_level - 1) + " ", text, flags=re.M)
    return text


def _ablation_lines(pool: list[TrialResult], fig_dir: Path, fig_link: str, tag: str) -> list[str]:
    """The gaze and reachability ablations of one detector and sensing, with their figures (``tag`` in names)."""
    lines: list[str] = []
    full = [r for r in pool if r.spec.variant == "full"]
    full_exp2 = [r for r in full if r.spec.campaign == "exp2"]
    full = full_exp2 or full
    no_gaze = [r for r in pool if r.spec.variant == "no_gaze"]
    no_reach = [r for r in pool if r.spec.variant == "no_reachability"]
    # the perception half alone (campaign perceive_gaze) compares the same way
    perceive_gaze = [r for r in pool if r.spec.variant == "perceive"]
    perceive_no_gaze = [r for r in pool if r.spec.variant == "perceive_no_gaze"]
    gaze_pairs = []
    if no_gaze:
        gaze_pairs.append((full, no_gaze, f"gaze_ablation{tag}.png", ""))
    if perceive_no_gaze:
        gaze_pairs.append(
            (perceive_gaze, perceive_no_gaze, f"gaze_ablation_perceive{tag}.png", " (perception half only)")
        )
    for with_gaze, without_gaze, png, note in gaze_pairs:
        if note:
            lines += [f"Trees perceive.xml and perceive_no_gaze.xml{note}.", ""]
        lines += gaze_ablation_lines(with_gaze, without_gaze)
        plots.gaze_ablation(with_gaze, without_gaze, fig_dir / png)
        caption = f"Mapping time with and without gaze control{note}, per pose, ours beside the thesis (cf. Fig. 5.18)"
        lines += [f"![{caption}]({fig_link}/{png})", "", f"*{caption}*", ""]
    if no_reach:
        lines += reachability_lines(full, no_reach)
    return lines


def _sibling_reference(results_dir: Path, results: Sequence[TrialResult]) -> list[TrialResult]:
    """exp1's results beside an exp2 directory that lacks the full system's trials (see ``bench exp2``)."""
    campaigns = {r.spec.campaign for r in results}
    has_full = any(r.spec.variant == "full" and r.spec.scenario == "scenario2" for r in results)
    sibling = results_dir.parent / "exp1"
    if campaigns == {"exp2"} and not has_full and (sibling / "trials").is_dir():
        return [r for r in load_results(sibling) if r.spec.scenario == "scenario2"]
    return []


def write_report(results_dir: Path | str, out: Path | str | None = None) -> Path:
    """Write ``REPORT.md`` (default: in ``results_dir``) with its figures in ``figures/`` beside it."""
    results_dir = Path(results_dir)
    results = load_results(results_dir)
    out_path = (
        Path(out) if out is not None else (results_dir if results_dir.is_dir() else results_dir.parent) / "REPORT.md"
    )
    fig_dir = out_path.parent / "figures"
    text = render_report(
        results,
        fig_dir,
        "figures",
        source=str(results_dir),
        commit=git_commit(),
        reference=_sibling_reference(results_dir, results),
    )
    write_atomic(out_path, text)
    return out_path


def write_results_md(results_dir: Path | str, results_md: Path | str) -> Path:
    """Regenerate the marked section of ``docs/results.md`` from campaign results, with the commit hash.

    The text between :data:`RESULTS_BEGIN` and :data:`RESULTS_END` is replaced; the rest of the file
    (the hand-written introduction) stays. Figures go to ``results/`` beside the file.

    Raises:
        UserError: the file lacks the markers.
    """
    results_dir, md = Path(results_dir), Path(results_md)
    results = load_results(results_dir)
    current = md.read_text(encoding="utf-8") if md.exists() else f"# Results\n\n{RESULTS_BEGIN}\n{RESULTS_END}\n"
    if RESULTS_BEGIN not in current or RESULTS_END not in current:
        raise UserError(
            f"has no results markers; put the lines {RESULTS_BEGIN!r} and {RESULTS_END!r} where the results go",
            where=str(md),
        )
    body = render_report(
        results, md.parent / "results", "results", source=str(results_dir), commit=git_commit(), heading_level=2
    )
    speed = speed_section(results_dir if results_dir.is_dir() else results_dir.parent)  # `bench speed`, if run
    if speed:
        body = f"{body.rstrip()}\n\n{speed}"
    head, _, rest = current.partition(RESULTS_BEGIN)
    _, _, tail = rest.partition(RESULTS_END)
    write_atomic(md, f"{head}{RESULTS_BEGIN}\n\n{body}\n{RESULTS_END}{tail}")
    return md
