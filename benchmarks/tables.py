"""The per-point files of a run, written and read back by the same code, and the crossing rows.

``points/<case>/<distributor>.csv.gz`` holds, per point and load, τ, the
status, the residuals, whether the backend claimed a solution and the
message (the columns of :data:`run_format.columns.POINTS`). :func:`write_outcomes`
writes it and then a done-marker with the wall times; :func:`read_outcomes`
rebuilds the same outcomes from both, so that a resumed run computes the same
tables as an uninterrupted one.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from benchmarks import metrics
from benchmarks.prepare import PreparedCase, coordinate_frame, set_tag
from distributors import Distribution, SolverReport, Status
from distributors.problem import Array
from run_format import RunPaths, read_table, write_csv, write_json
from run_format.files import read_json

STATUS_NAMES = np.array([member.name for member in Status])
STATUS_CODES = {member.name: int(member) for member in Status}


@dataclass
class LoadOutcome:
    """One distributor on one load of a case: its distribution, the wall time, and why it failed ('' if it ran)."""

    distribution: Distribution | None
    seconds: float
    message: str = ""


def failed_distribution(count: int, n_actuators: int, message: str) -> Distribution:
    """Every instance FAILED with ``message`` (a distributor that could not be built, or raised)."""
    nan = np.full(count, np.nan)
    return Distribution(
        torques=np.full((count, n_actuators), np.nan),
        status=np.full(count, Status.FAILED, dtype=np.int8),
        residual=nan,
        relative_residual=nan.copy(),
        limit_violation=nan.copy(),
        messages=np.full(count, message, dtype=object),
    )


def tau_columns(n_actuators: int) -> list[str]:
    """``tau_1`` … ``tau_r``."""
    return [f"tau_{actuator + 1}" for actuator in range(n_actuators)]


def point_frame(prepared: PreparedCase, name: str, load_index: int, result: Distribution) -> pd.DataFrame:
    """The per-point rows of one distributor on one load (the columns of :data:`run_format.columns.POINTS`).

    What does not depend on the distributor (distances to singularities, the
    kind of point) is in the case's analysis file, once, and ‖τ‖∞, ‖τ‖₂
    follow from the τ columns; only the distributor's own results are here.
    """
    case = prepared.case
    columns: dict[str, Any] = {"case": case.name, "distributor": name, "load": load_index}
    columns["load_label"] = case.load_labels[load_index]
    columns.update(coordinate_frame(case))
    for actuator, column in enumerate(tau_columns(result.torques.shape[1])):
        columns[column] = result.torques[:, actuator]
    columns["status"] = STATUS_NAMES[result.status]
    columns["residual"] = result.residual
    columns["relative_residual"] = result.relative_residual
    columns["limit_violation"] = result.limit_violation
    claimed = None if result.solver is None else result.solver.claimed_solved
    columns["solver_claimed"] = np.full(case.count, "", dtype=object) if claimed is None else np.where(claimed, "yes", "no")
    columns["message"] = result.messages
    return pd.DataFrame(columns)


def distribution_of(rows: pd.DataFrame, n_actuators: int) -> Distribution:
    """The :class:`Distribution` of one load's rows of a per-point file (what :func:`point_frame` wrote)."""
    claimed = rows["solver_claimed"].to_numpy()
    solver = None
    if not (claimed == "").all():
        solver = SolverReport.blank(len(rows))
        solver.claimed_solved[:] = claimed == "yes"
    return Distribution(
        torques=rows[tau_columns(n_actuators)].to_numpy(dtype=np.float64, copy=True),
        status=rows["status"].map(STATUS_CODES).to_numpy(dtype=np.int8),
        residual=rows["residual"].to_numpy(dtype=np.float64, copy=True),
        relative_residual=rows["relative_residual"].to_numpy(dtype=np.float64, copy=True),
        limit_violation=rows["limit_violation"].to_numpy(dtype=np.float64, copy=True),
        messages=rows["message"].to_numpy(dtype=object),
        solver=solver,
    )


def write_outcomes(paths: RunPaths, prepared: PreparedCase, name: str, outcomes: list[LoadOutcome]) -> None:
    """The per-point file, then the marker that says it is complete (each written atomically)."""
    frames = []
    for load_index, outcome in enumerate(outcomes):
        assert outcome.distribution is not None
        frames.append(point_frame(prepared, name, load_index, outcome.distribution))
    case = prepared.case.name
    write_csv(pd.concat(frames, ignore_index=True), paths.points(case, name))
    write_json({"loads": [{"seconds": o.seconds, "message": o.message} for o in outcomes]}, paths.done_marker(case, name))


def read_outcomes(paths: RunPaths, prepared: PreparedCase, name: str) -> list[LoadOutcome]:
    """The outcomes of a finished case × distributor, rebuilt from its per-point file and marker.

    Floats are written at round-trip precision, so every metric computed from
    these equals the one computed when the run first made them.
    """
    case = prepared.case
    marker = read_json(paths.done_marker(case.name, name))
    frame = read_table(paths.points(case.name, name), ("message", "solver_claimed"))
    outcomes = []
    for load_index, record in enumerate(marker["loads"]):
        rows = frame[frame["load"] == load_index]
        if len(rows) != case.count:
            raise ValueError(f"{paths.points(case.name, name)}: load {load_index} has {len(rows)} rows, expected {case.count}")
        distribution = distribution_of(rows, case.mechanism.n_actuators)
        outcomes.append(LoadOutcome(distribution, float(record["seconds"]), str(record["message"])))
    return outcomes


def crossing_rows(prepared: PreparedCase, name: str, load_index: int, result: Distribution) -> list[dict[str, Any]]:
    """Per singularity crossing of a path: the peak torque within its band, and away from every band."""
    case = prepared.case
    if case.layout != "path" or case.parameter is None or not prepared.crossings:
        return []
    peak, _ = metrics.point_norms(np.where(result.ok[:, None], result.torques, np.nan))
    bands, away = metrics.band_peaks(peak, case.parameter, prepared.crossing_s)
    return [
        {
            "case": case.name,
            "distributor": name,
            "load": load_index,
            "crossing": crossing.case,
            "set": set_tag(crossing.set_label),
            "kind": crossing.kind,
            "s": float(s),
            "band_half_width": metrics.BAND_HALF_WIDTH,
            "band_peak": band,
            "away_peak": away,
        }
        for crossing, s, band in zip(prepared.crossings, prepared.crossing_s, bands)
    ]


@dataclass
class PairResult:
    """What one case × distributor gives the tables: summary rows (gaps still to fill), crossing rows, norms.

    ``norms`` holds per load the per-point (‖τ‖∞, ‖τ‖₂) of the OK instances
    (NaN elsewhere), from which the gaps to the lower bounds are filled in.
    """

    rows: list[dict[str, Any]]
    crossings: list[dict[str, Any]]
    norms: list[tuple[Array, Array]]
