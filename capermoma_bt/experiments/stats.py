"""Campaign results loaded, grouped and summarised (mean and standard deviation per stage).

What the report (:mod:`capermoma_bt.experiments.report`) writes as tables; pure, no files written.
"""

from __future__ import annotations

import math
from collections import Counter, defaultdict
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from capermoma_bt.errors import UserError
from capermoma_bt.experiments.results import STAGES, TOTAL, TrialResult, load_result
from capermoma_bt.faults.report import fault_label
from capermoma_bt.robot.sensing import DEFAULT_SENSING, UNRECORDED_SENSING

#: Campaigns in the order the report shows them; others follow in name order.
CAMPAIGN_ORDER = ("exp1", "exp2", "exp3", "random")
#: How the report names a variant.
VARIANT_TITLES = {
    "full": "full",
    "no_gaze": "no gaze",
    "no_reachability": "no reachability",
    "perceive": "perceive",
    "perceive_no_gaze": "perceive, no gaze",
    "utility": "utility",
}


def load_results(path: Path | str) -> list[TrialResult]:
    """All results under ``path``: a result file, a campaign directory, or a root of campaign directories.

    A root may hold other roots one level down (``results/color/exp1``, as ``capermoma bench exp1
    --detector color --out results/color`` writes), so one report puts several detectors side by side.

    Raises:
        UserError: the path does not exist, holds no results, or a result file is unreadable.
    """
    path = Path(path)
    if path.is_file():
        return [load_result(path)]
    if not path.is_dir():
        raise UserError("no such file or directory; give a campaign directory such as results/exp1", where=str(path))
    if (path / "trials").is_dir():
        files = sorted((path / "trials").glob("*.json"))
    else:
        files = sorted([*path.glob("*/trials/*.json"), *path.glob("*/*/trials/*.json")])
    results = [load_result(f) for f in files if not f.name.startswith(".")]
    if not results:
        raise UserError("holds no trial results (trials/*.json); run `capermoma bench` first", where=str(path))
    return results


@dataclass(frozen=True)
class GroupKey:
    """Trials that are repetitions of one configuration: same campaign, world, variant, object, detector and sensing.

    ``sensing`` is the ``--sensing`` spec (canonical); an ablation of the default is labelled with it and
    compared with the thesis like the default (its variant is the task's, e.g. ``full``).
    """

    campaign: str
    world: str
    variant: str
    object_label: str
    detector: str = "oracle"
    sensing: str = DEFAULT_SENSING

    @property
    def label(self) -> str:
        scenario = self.world.replace("scenario", "Scenario ") if self.world.startswith("scenario") else self.world
        parts = [scenario]
        if self.variant != "full":
            parts.append(VARIANT_TITLES.get(self.variant, self.variant))
        if self.sensing != DEFAULT_SENSING:
            parts.append(f"sensing {self.sensing}")
        if self.object_label != "apple":
            parts.append(self.object_label.replace("_", " "))
        return ", ".join(parts) + f" [{self.detector}]"


#: Detectors in report order: the learned one is the headline, the oracle (upper bound) and the
#: colour detector (baseline) beside it.
DETECTOR_ORDER = ("learned", "oracle", "color")


def result_detector(result: TrialResult) -> str:
    """The detector a trial used: recorded in its metrics; results from before that was recorded
    ran the then default, ``oracle``, unless their options name another."""
    return str(result.metrics.get("detector") or result.spec.options.get("detector") or "oracle")


def result_sensing(result: TrialResult) -> str:
    """The sensing a trial ran with (``--sensing``, canonical form); results that record none ran ``ideal``."""
    return str(result.metrics.get("sensing") or result.spec.options.get("sensing") or UNRECORDED_SENSING)


def group_key(result: TrialResult) -> GroupKey:
    s = result.spec
    faults = fault_label(result)  # trials under faults (docs/faults.md) are a group of their own
    variant = f"{s.variant}, faults {faults}" if faults else s.variant
    sensing = result_sensing(result)  # an ablation of the default (honest) sensing is a group of its own
    if s.campaign == "generated":  # one world per trial: the features tables break it down instead
        return GroupKey(s.campaign, "generated worlds", variant, "any object", result_detector(result), sensing)
    return GroupKey(s.campaign, s.scenario, variant, s.object_label or "apple", result_detector(result), sensing)


def detector_rank(name: str) -> int:
    return DETECTOR_ORDER.index(name) if name in DETECTOR_ORDER else len(DETECTOR_ORDER)


def campaign_rank(name: str) -> tuple[int, str]:
    return (CAMPAIGN_ORDER.index(name), name) if name in CAMPAIGN_ORDER else (len(CAMPAIGN_ORDER), name)


def variant_rank(name: str) -> int:
    order = ("full", "no_gaze", "no_reachability", "perceive", "perceive_no_gaze", "utility")
    return order.index(name) if name in order else len(order)


def group_results(results: Iterable[TrialResult]) -> dict[GroupKey, list[TrialResult]]:
    """Results by group, groups in report order, trials by pose and id within a group."""
    groups: dict[GroupKey, list[TrialResult]] = defaultdict(list)
    for result in results:
        groups[group_key(result)].append(result)
    ordered = sorted(
        groups,
        key=lambda k: (
            campaign_rank(k.campaign),
            k.world,
            variant_rank(k.variant),
            k.object_label,
            detector_rank(k.detector),
            k.detector,
            k.sensing != DEFAULT_SENSING,
            k.sensing,
        ),
    )
    return {k: sorted(groups[k], key=lambda r: (r.spec.pose, r.spec.trial_id)) for k in ordered}


def mean_std(values: Sequence[float]) -> tuple[float, float]:
    """Mean and sample standard deviation (n - 1, as the thesis); nan where undefined."""
    if not values:
        return math.nan, math.nan
    arr = np.asarray(values, dtype=float)
    return float(arr.mean()), float(arr.std(ddof=1)) if arr.size > 1 else math.nan


def timed(results: Sequence[TrialResult]) -> list[TrialResult]:
    """The trials whose times count: those that ran to their end (not ``error``)."""
    return [r for r in results if r.outcome != "error"]


@dataclass(frozen=True)
class GroupStats:
    """Our numbers for one group."""

    n: int
    n_timed: int
    successes: int
    stage: dict[str, tuple[float, float]]  # stage or total -> (mean, std) of sim + compute seconds
    sim_total: tuple[float, float]
    compute_total: tuple[float, float]
    wall: tuple[float, float]
    over_oracle: tuple[float, float] | None  # per-trial total / oracle bound
    oracle: tuple[float, float] | None
    reasons: Counter
    placed: int | None = None  # trials whose tree places: how many put the object down in the region


#: Key of the time up to the grasp: the total without the place stage, which the thesis did not have
#: (its total ends with the lift) and the oracle's bound does not include either.
TO_GRASP = "to_grasp"


def to_grasp_s(result: TrialResult) -> float:
    """The trial's total time without the place stage (sim + compute seconds)."""
    return result.total.total_s - result.stages["place"].total_s


def group_stats(results: Sequence[TrialResult]) -> GroupStats:
    ran = timed(results)
    stage = {name: mean_std([r.stage(name).total_s for r in ran]) for name in (*STAGES, TOTAL)}
    stage[TO_GRASP] = mean_std([to_grasp_s(r) for r in ran])
    bounded = [r for r in ran if r.metrics.get("oracle_lower_bound_s")]
    ratios = [to_grasp_s(r) / float(r.metrics["oracle_lower_bound_s"]) for r in bounded]
    return GroupStats(
        n=len(results),
        n_timed=len(ran),
        successes=sum(r.succeeded for r in results),
        stage=stage,
        sim_total=mean_std([r.total.sim_s for r in ran]),
        compute_total=mean_std([r.total.compute_s for r in ran]),
        wall=mean_std([r.wall_s for r in results]),
        over_oracle=mean_std(ratios) if ratios else None,
        oracle=mean_std([float(r.metrics["oracle_lower_bound_s"]) for r in bounded]) if bounded else None,
        reasons=Counter(r.failure_reason or "(no reason given)" for r in results if not r.succeeded),
        placed=(
            sum(bool(r.metrics.get("placed")) for r in results) if any("placed" in r.metrics for r in results) else None
        ),
    )
