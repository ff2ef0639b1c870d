"""Trial results as CSV: one row per trial, in the thesis' columns (its appendix A) followed by ours.

:func:`write_csv` writes a campaign's file; :func:`append_csv_row` adds a ``capermoma run``'s row to
a log, as the thesis' logger did.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence
from pathlib import Path

from capermoma_bt.errors import UserError
from capermoma_bt.experiments.observer import LOCALISATION_METRICS
from capermoma_bt.experiments.results import STAGES, TOTAL, TrialResult, write_atomic
from capermoma_bt.robot.sensing import UNRECORDED_SENSING

#: The thesis' columns (appendix A, code listing A.1), in its order; times are sim + compute seconds.
THESIS_CSV_COLUMNS: tuple[str, ...] = (
    "run_number",
    "exploration_time",
    "mapping_time",
    "placement_time",
    "navigation_time",
    "grasp_time",
    "total_time",
)
#: Our columns after the thesis' ones.
EXTRA_CSV_COLUMNS: tuple[str, ...] = (
    "place_time",
    "other_time",
    "campaign",
    "trial_id",
    "scenario",
    "world",
    "pose",
    "object",
    "variant",
    "seed",
    "outcome",
    "failure_reason",
    *(f"{stage}_{part}" for stage in (*STAGES, TOTAL) for part in ("sim_s", "compute_s")),
    "wall_s",
    "oracle_lower_bound_s",
    "total_over_oracle",
    "base_contacts",
    "object_displacement_m",
    "trajectory_sha256",
    "run_command",
    "detector",
    "detector_weights_sha256",
    "faults",
    "sensing",
    *LOCALISATION_METRICS,
)
CSV_COLUMNS: tuple[str, ...] = THESIS_CSV_COLUMNS + EXTRA_CSV_COLUMNS


def _fmt(value: float) -> str:
    return f"{value:.3f}"


def csv_row(result: TrialResult, run_number: int) -> dict[str, str]:
    """One CSV row (column -> text) for a result; ``run_number`` counts from 1 as in the thesis."""
    row: dict[str, str] = {"run_number": str(run_number)}
    for stage in (*STAGES, TOTAL):
        t = result.stage(stage)
        row[f"{stage}_time"] = _fmt(t.total_s)
        row[f"{stage}_sim_s"] = _fmt(t.sim_s)
        row[f"{stage}_compute_s"] = _fmt(t.compute_s)
    spec = result.spec
    row.update(
        {
            "campaign": spec.campaign,
            "trial_id": spec.trial_id,
            "scenario": spec.scenario,
            "world": spec.world,
            "pose": str(spec.pose),
            "object": spec.object_label or "",
            "variant": spec.variant,
            "seed": str(spec.seed),
            "outcome": result.outcome,
            "failure_reason": result.failure_reason,
            "wall_s": _fmt(result.wall_s),
        }
    )
    oracle = result.metrics.get("oracle_lower_bound_s")
    row["oracle_lower_bound_s"] = _fmt(float(oracle)) if oracle is not None else ""
    row["total_over_oracle"] = _fmt(result.total.total_s / float(oracle)) if oracle else ""
    for key in ("base_contacts", "object_displacement_m", "trajectory_sha256", "detector", "detector_weights_sha256"):
        value = result.metrics.get(key)
        row[key] = "" if value is None else str(value)
    row["faults"] = str(result.metrics.get("faults") or spec.options.get("faults") or "")  # docs/faults.md
    # a result that names no sensing was written before the default became honest: it ran ideal
    row["sensing"] = str(result.metrics.get("sensing") or spec.options.get("sensing") or UNRECORDED_SENSING)
    for key in LOCALISATION_METRICS:  # only under --sensing odometry
        value = result.metrics.get(key)
        row[key] = "" if value is None else str(value)
    row["run_command"] = result.run_command
    return {column: row.get(column, "") for column in CSV_COLUMNS}


def results_to_csv(results: Sequence[TrialResult]) -> str:
    """The CSV text of results: a header and one row per result, numbered from 1."""
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(CSV_COLUMNS), lineterminator="\n")
    writer.writeheader()
    for number, result in enumerate(results, start=1):
        writer.writerow(csv_row(result, number))
    return buffer.getvalue()


def write_csv(results: Sequence[TrialResult], path: Path) -> None:
    """Write all results to one CSV file, atomically (replacing it)."""
    write_atomic(Path(path), results_to_csv(results))


def append_csv_row(result: TrialResult, path: Path) -> int:
    """Append one row to a CSV log, as the thesis' logger did: a new file gets the header first.

    Returns:
        The row's run number (1 for a new file).

    Raises:
        UserError: the file exists with other columns.
    """
    path = Path(path)
    number = 1
    if path.exists() and path.stat().st_size > 0:
        with path.open(newline="", encoding="utf-8") as handle:
            reader = csv.reader(handle)
            header = next(reader, [])
            rows = sum(1 for _ in reader)
        if tuple(header) != CSV_COLUMNS:
            raise UserError("exists with other columns; write the row to a new file", where=str(path))
        number = rows + 1
        mode = "a"
    else:
        path.parent.mkdir(parents=True, exist_ok=True)
        mode = "w"
    with path.open(mode, newline="", encoding="utf-8") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(CSV_COLUMNS), lineterminator="\n")
        if mode == "w":
            writer.writeheader()
        writer.writerow(csv_row(result, number))
    return number
