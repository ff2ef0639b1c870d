"""The report's fault section: success (lifted, placed) under each fault beside the fault-free run."""

from __future__ import annotations

from collections import Counter, defaultdict
from collections.abc import Sequence
from typing import Any

from capermoma_bt.faults.spec import fault_names

#: The share of trials a fault may cost at most (issue 12: at least 80 % lifted under each fault).
TARGET_LIFTED = 0.8


def result_faults(result: Any) -> str:
    """The fault spec a trial ran under ("" for none): recorded in its metrics, else its options."""
    return str(result.metrics.get("faults") or result.spec.options.get("faults") or "")


def fault_label(result: Any) -> str:
    """The names of the faults a trial ran under, joined by '+' ("" for none)."""
    try:
        return "+".join(fault_names(result_faults(result)))
    except Exception:  # noqa: BLE001 - a spec from an older version: show it as it is
        return result_faults(result)


def _reason_class(reason: str) -> str:
    return reason.split(":")[0].strip() if reason else ""


def fault_lines(results: Sequence[Any]) -> list[str]:
    """The Markdown of the fault section, or ``[]`` when no trial ran under a fault."""
    by_fault: dict[str, list[Any]] = defaultdict(list)
    specs: dict[str, str] = {}
    for r in results:
        label = fault_label(r)
        by_fault[label].append(r)
        specs.setdefault(label, result_faults(r))
    if set(by_fault) <= {""}:
        return []
    order = [""] + sorted(k for k in by_fault if k)
    order = [k for k in order if k in by_fault]
    worlds = sorted({r.spec.scenario for r in results})
    reference = {(r.spec.scenario, r.spec.pose, r.spec.seed): r for r in by_fault.get("", [])}

    def cell(group: list[Any]) -> tuple[str, str, str]:
        n = len(group)
        lifted = sum(r.outcome == "success" for r in group)
        placed_known = [r for r in group if "placed" in r.metrics]
        placed = sum(bool(r.metrics.get("placed")) for r in placed_known)
        return (
            f"{lifted}/{n}" + (f" ({100.0 * lifted / n:.0f} %)" if n else ""),
            f"{placed}/{len(placed_known)}" if placed_known else "–",
            str(n),
        )

    lines = [
        "## Faults",
        "",
        "Each fault alone, on the same trials (same seeds) as the fault-free run; lifted is the thesis' "
        "success criterion (held and lifted 5 cm, ground truth), placed our addition. The tree is never told "
        f"of a fault: what it recovers, it recovers from what it senses. Target: at least "
        f"{TARGET_LIFTED * 100:.0f} % lifted under each fault. Faults and parameters: docs/faults.md.",
        "",
    ]
    header = ["faults", "trials", "lifted", "placed", "lost vs fault-free", "failure reasons", "what the faults did"]
    rows = []
    for key in order:
        group = by_fault[key]
        lifted, placed, n = cell(group)
        lost = [
            r
            for r in group
            if key
            and r.outcome != "success"
            and reference.get((r.spec.scenario, r.spec.pose, r.spec.seed)) is not None
            and reference[(r.spec.scenario, r.spec.pose, r.spec.seed)].outcome == "success"
        ]
        reasons = Counter(_reason_class(r.failure_reason) for r in group if r.outcome != "success")
        counts: Counter = Counter()
        for r in group:
            counts.update({k: int(v) for k, v in (r.metrics.get("fault_counts") or {}).items()})
        acted = ", ".join(f"{k} {v}x" for k, v in sorted(counts.items())) or "–"
        rows.append(
            [
                f"`{specs[key]}`" if key else "none (reference)",
                n,
                lifted,
                placed,
                str(len(lost)) if key else "–",
                ", ".join(f"{k} ×{v}" for k, v in reasons.most_common()) or "–",
                acted,
            ]
        )
    lines += _table(header, rows)
    lines += ["### Lifted per scenario", ""]
    rows = []
    for key in order:
        group = by_fault[key]
        row = [key or "none"]
        for world in worlds:
            sub = [r for r in group if r.spec.scenario == world]
            row.append(cell(sub)[0].split(" ")[0] if sub else "–")
        rows.append(row)
    lines += _table(["faults", *worlds], rows)
    failed = [r for key in order if key for r in by_fault[key] if r.outcome != "success"]
    if failed:
        lines += ["### Trials that failed under a fault", ""]
        lines += _table(
            ["trial", "outcome", "reason", "fault events"],
            [
                [
                    r.spec.trial_id,
                    r.outcome,
                    (r.failure_reason or "")[:160],
                    "; ".join((r.metrics.get("fault_events") or [])[:3])[:200] or "–",
                ]
                for r in failed
            ],
        )
    return lines


def _table(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> list[str]:
    def esc(v: Any) -> str:
        return str(v).replace("|", "\\|").replace("\n", " ")

    out = ["| " + " | ".join(map(esc, header)) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(map(esc, row)) + " |" for row in rows]
    return out + [""]
