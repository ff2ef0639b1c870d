"""The report's figures (matplotlib, Agg backend: no display needed).

* :func:`stage_bars`: per group, each stage's mean with a std error bar, ours (simulated seconds solid,
  compute seconds stacked on top, lighter) beside the thesis' (grey), like thesis Fig. 5.3.
* :func:`gaze_ablation`: mapping time with and without gaze per pose, ours beside the thesis', like
  Fig. 5.18.
* :func:`success_bars`: the success rate per group, ours beside the thesis', with k/n labels.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402 - after choosing the backend
import numpy as np  # noqa: E402

from capermoma_bt.experiments import thesis  # noqa: E402
from capermoma_bt.experiments.observer import TrialObserver  # noqa: E402
from capermoma_bt.experiments.results import THESIS_STAGES, TrialResult  # noqa: E402

_OURS = "#1f77b4"
_OURS_COMPUTE = "#9ecae1"
_THESIS = "#a0a0a0"
_NO_GAZE = "#d62728"
_NO_GAZE_THESIS = "#f4a6a6"


def _ms(values: Sequence[float]) -> tuple[float, float]:
    if not values:
        return math.nan, 0.0
    arr = np.asarray(values, dtype=float)
    return float(arr.mean()), float(arr.std(ddof=1)) if arr.size > 1 else 0.0


def _timed(results: Sequence[TrialResult]) -> list[TrialResult]:
    return [r for r in results if r.outcome != "error"]


def _save(fig: plt.Figure, path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)


def stage_bars(groups: dict, path: Path, *, title: str) -> Path:
    """Stage times per group (one panel each): ours stacked sim + compute with std, the thesis' with std."""
    keys = list(groups)
    cols = min(len(keys), 2)
    rows = math.ceil(len(keys) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(6.2 * cols, 3.9 * rows), squeeze=False)
    x = np.arange(len(THESIS_STAGES))
    width = 0.38
    for ax, key in zip(axes.flat, keys, strict=False):  # the grid may have more axes than groups
        ran = _timed(groups[key])
        sim = [_ms([r.stages[s].sim_s for r in ran])[0] for s in THESIS_STAGES]
        comp = [_ms([r.stages[s].compute_s for r in ran])[0] for s in THESIS_STAGES]
        total = [_ms([r.stages[s].total_s for r in ran]) for s in THESIS_STAGES]
        ax.bar(x - width / 2, sim, width, color=_OURS, label="ours: simulated")
        ax.bar(x - width / 2, comp, width, bottom=sim, color=_OURS_COMPUTE, label="ours: compute")
        spread = [i for i, (_, sd) in enumerate(total) if sd > 0]  # no zero-length caps for a single trial
        if spread:
            ax.errorbar(
                x[spread] - width / 2,
                [total[i][0] for i in spread],
                yerr=[total[i][1] for i in spread],
                fmt="none",
                ecolor="black",
                capsize=3,
                lw=1,
            )
        ref = thesis.reference_for(key.world, key.variant, key.object_label)
        if ref is not None and ref.mean:
            std = ref.std or {}
            ax.bar(
                x + width / 2,
                [ref.mean[s] for s in THESIS_STAGES],
                width,
                color=_THESIS,
                label="thesis",
                yerr=[std.get(s, 0.0) for s in THESIS_STAGES] if std else None,
                capsize=3,
                error_kw={"lw": 1},
            )
        else:
            ax.text(
                0.98,
                0.95,
                "no thesis times for this group",
                transform=ax.transAxes,
                ha="right",
                va="top",
                fontsize=9,
                color="dimgray",
            )
        # up to the lift, as the thesis counted (our place stage is not in its bars either)
        ours_total = _ms([r.total.total_s - r.stages["place"].total_s for r in ran])[0]
        theirs = f", thesis {ref.mean['total']:.0f} s" if ref is not None and ref.mean else ""
        ax.set_title(f"{key.label} (n={len(ran)}): to the lift {ours_total:.0f} s{theirs}", fontsize=10)
        ax.set_xticks(x, [s.capitalize() for s in THESIS_STAGES], fontsize=9)
        ax.set_ylabel("time (s)")
        ax.set_ylim(bottom=0)
        ax.grid(axis="y", alpha=0.3)
        ax.set_axisbelow(True)
    for ax in list(axes.flat)[len(keys) :]:
        ax.set_visible(False)
    handles, labels = axes.flat[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper center", ncol=3, bbox_to_anchor=(0.5, 1.0), frameon=False)
    fig.suptitle(f"{title}\n(error bars: ± 1 standard deviation)", y=1.08, fontsize=12)
    fig.tight_layout()
    _save(fig, path)
    return path


def gaze_ablation(full: Sequence[TrialResult], no_gaze: Sequence[TrialResult], path: Path) -> Path:
    """Mapping time with and without gaze per pose (thesis trial number), ours and the thesis'."""
    fig, (ax_ours, ax_thesis) = plt.subplots(1, 2, figsize=(11, 3.8), sharey=True)
    poses = sorted({r.spec.pose for r in list(full) + list(no_gaze)})
    x = np.arange(len(poses))
    width = 0.38

    def per_pose(results: Sequence[TrialResult]) -> tuple[list[float], list[float]]:
        pairs = [_ms([r.stages["mapping"].total_s for r in _timed(results) if r.spec.pose == p]) for p in poses]
        return [m for m, _ in pairs], [s for _, s in pairs]

    for results, offset, colour, label in (
        (full, -width / 2, _OURS, "with gaze"),
        (no_gaze, width / 2, _NO_GAZE, "without gaze"),
    ):
        means, stds = per_pose(results)
        ax_ours.bar(x + offset, means, width, yerr=stds, capsize=3, color=colour, label=label, error_kw={"lw": 1})
    ax_ours.set_xticks(x, [str(p + 1) for p in poses])
    ax_ours.set_title("ours (simulated + compute)", fontsize=10)
    ax_ours.set_xlabel("pose (thesis trial number)")
    ax_ours.set_ylabel("mapping time (s)")

    t_full = [t.times["mapping"] for t in thesis.EXP1["scenario2"].trials]
    t_ng = [t.times["mapping"] for t in thesis.ABLATION_NO_GAZE.trials]
    tx = np.arange(len(t_full))
    ax_thesis.bar(tx - width / 2, t_full, width, color=_THESIS, label="with gaze")
    ax_thesis.bar(tx + width / 2, t_ng, width, color=_NO_GAZE_THESIS, label="without gaze")
    ax_thesis.set_xticks(tx, [str(i + 1) for i in tx])
    ax_thesis.set_title("thesis (Tables 5.3, 5.9)", fontsize=10)
    ax_thesis.set_xlabel("trial")

    for ax, (with_mean, without_mean) in (
        (
            ax_ours,
            (
                _ms([r.stages["mapping"].total_s for r in _timed(full)])[0],
                _ms([r.stages["mapping"].total_s for r in _timed(no_gaze)])[0],
            ),
        ),
        (ax_thesis, (float(np.mean(t_full)), float(np.mean(t_ng)))),
    ):
        ax.legend(fontsize=9, loc="upper left")
        ax.grid(axis="y", alpha=0.3)
        ax.set_axisbelow(True)
        if math.isfinite(with_mean) and math.isfinite(without_mean) and without_mean > 0:
            ax.text(
                0.98,
                0.95,
                f"means {with_mean:.1f} vs {without_mean:.1f} s\n"
                f"gaze saves {100 * (1 - with_mean / without_mean):.0f} %",
                transform=ax.transAxes,
                ha="right",
                va="top",
                fontsize=9,
                bbox={"facecolor": "white", "alpha": 0.8, "lw": 0},
            )
    fig.suptitle("Scenario 2: mapping time with and without gaze control", fontsize=12)
    fig.tight_layout()
    _save(fig, path)
    return path


def success_bars(groups: dict, path: Path, *, title: str) -> Path:
    """Success rate per group, ours beside the thesis', each bar labelled k/n."""
    keys = list(groups)
    fig, ax = plt.subplots(figsize=(max(4.5, 1.5 * len(keys) + 2), 3.6))
    x = np.arange(len(keys))
    width = 0.38
    ours = [(sum(r.succeeded for r in groups[k]), len(groups[k])) for k in keys]
    refs = [thesis.reference_for(k.world, k.variant, k.object_label) for k in keys]
    ax.bar(x - width / 2, [100 * k / n for k, n in ours], width, color=_OURS, label="ours")
    for xi, (k, n) in zip(x, ours, strict=True):
        ax.text(xi - width / 2, 100 * k / n + 2, f"{k}/{n}", ha="center", fontsize=9)
    theirs = [(r.successes, r.trials) if r is not None and r.successes is not None else None for r in refs]
    if any(t is not None for t in theirs):
        ax.bar(x + width / 2, [100 * t[0] / t[1] if t else 0.0 for t in theirs], width, color=_THESIS, label="thesis")
        for xi, t in zip(x, theirs, strict=True):
            ax.text(
                xi + width / 2,
                (100 * t[0] / t[1] + 2) if t else 2,
                f"{t[0]}/{t[1]}" if t else "not\nreported",
                ha="center",
                fontsize=8 if t is None else 9,
                color="black" if t else "dimgray",
            )
    ax.set_xticks(x, [k.label for k in keys], fontsize=9, rotation=15 if len(keys) > 4 else 0)
    ax.set_ylabel("success (%)")
    ax.set_ylim(0, 132)  # room above 100 % for the labels and the legend
    ax.set_yticks([0, 20, 40, 60, 80, 100])
    ax.legend(fontsize=9, loc="upper center", ncol=2, framealpha=1.0)
    ax.set_title(title, fontsize=11)
    ax.grid(axis="y", alpha=0.3)
    ax.set_axisbelow(True)
    fig.tight_layout()
    _save(fig, path)
    return path


def draw_trial_map(path: Path, context, observer: TrialObserver, title: str = "") -> None:
    """Top-down PNG: the occupancy grid the robot built, its path, the target (estimate and truth)."""
    model = context.services.get("world_model")
    fig, ax = plt.subplots(figsize=(7, 7), dpi=110)
    if model is not None:
        grid = model.grid
        img = np.full(grid.shape, 0.5)
        img[grid.free()] = 1.0
        img[grid.occupied()] = 0.0
        x0, y0 = grid.origin
        h, w = grid.shape
        ax.imshow(
            img,
            origin="lower",
            cmap="gray",
            vmin=0,
            vmax=1,
            extent=(x0, x0 + w * grid.resolution, y0, y0 + h * grid.resolution),
            interpolation="nearest",
        )
    if observer.path:
        pts = np.array(observer.path)
        ax.plot(pts[:, 0], pts[:, 1], "-", color="tab:blue", lw=1.5, label="robot path")
        ax.plot(pts[0, 0], pts[0, 1], "o", color="tab:blue", ms=7, label="start")
    gt = observer.session.world.ground_truth
    pos, _ = gt.target_start_pose()
    ax.plot(pos[0], pos[1], "*", color="tab:red", ms=14, label=f"target at the start ({gt.target_label}, truth)")
    end, _ = gt.pose(gt.target_name)
    if np.linalg.norm(np.asarray(end[:2]) - np.asarray(pos[:2])) > 0.05:
        ax.plot(end[0], end[1], "o", mfc="none", mec="tab:red", ms=12, mew=2, label="target at the end (truth)")
    if model is not None and model.target_estimate is not None:
        est = model.target_estimate
        ax.plot(est[0], est[1], "x", color="tab:orange", ms=10, mew=2, label="target estimate")
    place = observer.session.world.place_target
    if place:
        cx, cy = np.asarray(place["center"], float)[:2]
        sx, sy = np.asarray(place["size"], float)[:2]
        ax.add_patch(
            plt.Rectangle((cx - sx / 2, cy - sy / 2), sx, sy, fill=False, ec="tab:green", lw=1.5, label="place region")
        )
    if observer.path:
        pts = np.array(observer.path)
        lo = np.minimum(pts[:, :2].min(axis=0), pos[:2]) - 2.0
        hi = np.maximum(pts[:, :2].max(axis=0), pos[:2]) + 2.0
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title, fontsize=9)
    ax.legend(loc="upper right", fontsize=7)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
